# headcal export and headcal replay through the real binary, in Debian's python3. export_scipy:
# every format parsed back and its rotation convention checked against SciPy's Rotation
# (label unit, under a second). replay_demo: one `headcal demo` calibration per cell (the SCARA
# in hold mode, the six-joint arm in reapproach mode; the simulated cell and headcald, in the
# demo's own network namespace) replayed with its config, with a changed sensor scale and
# stored (label e2e, about 45 s).
find_program(HEADCAL_DEBIAN_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(HEADCAL_DEBIAN_PYTHON3)
  add_test(NAME export_scipy COMMAND ${HEADCAL_DEBIAN_PYTHON3}
                                     ${CMAKE_CURRENT_SOURCE_DIR}/export_scipy.py $<TARGET_FILE:headcal>)
  set_tests_properties(export_scipy PROPERTIES LABELS "unit" TIMEOUT 60)
  add_test(NAME replay_demo COMMAND ${HEADCAL_DEBIAN_PYTHON3}
                                    ${CMAKE_CURRENT_SOURCE_DIR}/replay_demo.py $<TARGET_FILE:headcal>
                                    ${PROJECT_SOURCE_DIR})
  set_tests_properties(replay_demo PROPERTIES LABELS "e2e" TIMEOUT 300)
endif()
