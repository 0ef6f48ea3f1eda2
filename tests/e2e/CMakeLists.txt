# End to end: headcald against the simulated cell (headcal sim), each a real process that says
# READY=1 (a notify socket, a ready pipe), in a private network namespace with real LCM
# multicast on lo that the harness makes for itself. One ctest entry per scenario (Check's
# CK_RUN_CASE picks it). Label: e2e.
add_executable(e2e_calibration e2e_calibration.c)
target_link_libraries(e2e_calibration PRIVATE headcal_test_harness)
add_dependencies(e2e_calibration headcal headcald)

set(e2e_env "CK_VERBOSITY=normal;CK_DEFAULT_TIMEOUT=280;HEADCAL_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
            "HEADCAL_BIN=$<TARGET_FILE:headcal>;HEADCALD_BIN=$<TARGET_FILE:headcald>")
foreach(case lcm_hold lcm_reapproach manual_hold manual_reapproach restart two_cells
             arm6_lcm_hold arm6_lcm_reapproach arm6_manual_hold arm6_manual_reapproach)
  add_test(NAME e2e_${case} COMMAND e2e_calibration)
  set_tests_properties(e2e_${case} PROPERTIES LABELS "e2e" TIMEOUT 300
                       ENVIRONMENT "${e2e_env};CK_RUN_CASE=${case}")
endforeach()

# The same run over SocketCAN vcan0, inside the VM harness when the host kernel has no CAN.
if(EXISTS ${PROJECT_SOURCE_DIR}/tests/vcan/run-in-vm)
  add_test(NAME e2e_vcan_hold
           COMMAND ${PROJECT_SOURCE_DIR}/tests/vcan/run-in-vm --timeout 1400 --
                   $<TARGET_FILE:e2e_calibration>)
  # run-in-vm hands the host's environment to the command
  set_tests_properties(e2e_vcan_hold PROPERTIES LABELS "e2e;vcan" TIMEOUT 1500 ENVIRONMENT
                       "${e2e_env};CK_RUN_CASE=vcan_hold;CK_DEFAULT_TIMEOUT=1300")
  if(TEST vcan_cache)
    set_tests_properties(e2e_vcan_hold PROPERTIES FIXTURES_REQUIRED vcan_cache)
  endif()
endif()

# N calibrations of the cell against `headcal accuracy`'s prediction for the same error model
# (docs/accuracy.md): the spread of the head offset and sensor zero errors within chi-square bounds.
add_executable(e2e_accuracy e2e_accuracy.c)
target_link_libraries(e2e_accuracy PRIVATE headcal_test_harness)
add_dependencies(e2e_accuracy headcal headcald)
add_test(NAME e2e_accuracy COMMAND e2e_accuracy)
set_tests_properties(e2e_accuracy PROPERTIES LABELS "e2e" TIMEOUT 600
                     ENVIRONMENT "${e2e_env};CK_DEFAULT_TIMEOUT=580;CK_RUN_CASE=agrees_with_predictor")
# The same for reapproach and the worst station, the SCARA's against the predictor and the
# six-joint arm's against the daemon's own sigmas (8 calibrations each, about a minute).
foreach(case scara_reapproach scara_worst_hold scara_worst_reapproach arm6_hold arm6_reapproach
             arm6_worst_hold)
  add_test(NAME e2e_accuracy_${case} COMMAND e2e_accuracy)
  set_tests_properties(e2e_accuracy_${case} PROPERTIES LABELS "e2e" TIMEOUT 600
                       ENVIRONMENT "${e2e_env};CK_DEFAULT_TIMEOUT=580;CK_RUN_CASE=${case}")
endforeach()

# headcal verify against the running daemon and the cell: a check within tolerance (exit 0),
# then one after the x gauge's zero moved (exit 4), and headcal history and status flagging it.
add_executable(e2e_verify e2e_verify.c)
target_link_libraries(e2e_verify PRIVATE headcal_test_harness)
add_dependencies(e2e_verify headcal headcald)
add_test(NAME e2e_verify COMMAND e2e_verify)
set_tests_properties(e2e_verify PROPERTIES LABELS "e2e" TIMEOUT 300
                     ENVIRONMENT "${e2e_env};CK_DEFAULT_TIMEOUT=280")
