# One Check suite per module, through its headers, linked against the library it tests (the
# core, the simulated cell, the CLI). CK_VERBOSITY=normal prints Check's summary line;
# CK_FORK=yes isolates crashes. Label: unit.
set(HEADCAL_CORE_SUITES
    test_kin_scara test_kin_dh test_plan_scara test_plan_chain test_eval test_config
    test_config_corpus test_daemon_cfg test_sensor_cfg test_sensor_decode test_can_decode
    test_cycle test_store test_log test_lcm_check test_lcmtypes test_link
    test_clock test_rng
    test_export)
# Against the simulated cell or its encoder node (the CANopen master, the acquisition thread).
set(HEADCAL_SIM_SUITES test_sim test_sim_cell test_canopen test_acq)
# Through the CLI's subcommands too (plan and map, accuracy, the control socket's client).
set(HEADCAL_CLI_SUITES test_cli_plan test_accuracy
    test_replay test_history test_control)

function(headcal_unit_suite name)
  add_executable(${name} ${name}.c)
  target_link_libraries(${name} PRIVATE ${ARGN} PkgConfig::CHECK)
  add_test(NAME ${name} COMMAND ${name})
  # a hung suite must not eat CI's time: the longest, test_plan_chain, takes about 6 min
  # under the sanitizers
  set_tests_properties(${name} PROPERTIES LABELS "unit" TIMEOUT 900 ENVIRONMENT
                       "CK_VERBOSITY=normal;CK_FORK=yes;HEADCAL_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endfunction()
foreach(t ${HEADCAL_CORE_SUITES})
  headcal_unit_suite(${t} headcal_core)
endforeach()
foreach(t ${HEADCAL_SIM_SUITES})
  headcal_unit_suite(${t} headcal_sim)
endforeach()
foreach(t ${HEADCAL_CLI_SUITES})
  headcal_unit_suite(${t} headcal_cli)
endforeach()
# The daemon's translation between messages and the cycle (src/headcald/daemon_msg.h).
headcal_unit_suite(test_daemon_msg headcald_msg)
# Unit suites that inject faults also run with `ctest -L faults` (docs/reliability.md).
foreach(t test_config_corpus test_lcm_check test_store test_cycle test_canopen)
  set_property(TEST ${t} APPEND PROPERTY LABELS faults)
endforeach()

# The integration tests' process harness (harness.h): the programs as child processes with a
# log and a notify socket each, one reader thread for every notify socket, stop by PID.
add_library(headcal_test_harness STATIC harness.c)
target_link_libraries(headcal_test_harness PUBLIC headcal_sim PkgConfig::CHECK Threads::Threads)
# The CLI suites that capture a subcommand's output (harness_capture).
foreach(t test_cli_plan test_history)
  target_link_libraries(${t} PRIVATE headcal_test_harness)
endforeach()
# test_cli_plan reads the plots' pixels back (libpng).
find_package(PNG REQUIRED)
target_link_libraries(test_cli_plan PRIVATE PNG::PNG)

# Harnesses with rules of their own. vcan first: it defines the VM fixture the others use.
add_subdirectory(vcan)     # SocketCAN in a QEMU VM (label vcan)
add_subdirectory(can)      # the CAN layer and CANopen master on vcan
add_subdirectory(modbus)   # Modbus against pymodbus, mbpoll, the simulated gauge
add_subdirectory(lcm)      # lcm-spy, C/Python/Java encodings
add_subdirectory(daemon)   # headcald against the simulated cell (integration)
add_subdirectory(e2e)      # whole calibrations end to end
add_subdirectory(faults)   # fault injection against the running daemon
add_subdirectory(security) # trusted control: the operator socket, the authenticated link
add_subdirectory(cellvm)   # the packages and the service under systemd in a VM (as root)
add_subdirectory(systemd)  # the unit, verified and scored offline
add_subdirectory(sanitize) # sanitizer exceptions for third-party code
add_subdirectory(fuzz)     # libFuzzer targets (HEADCAL_FUZZ=ON only)
add_subdirectory(export)   # headcal export against SciPy, headcal replay of a demo calibration

# The core depends on no deliverable (CMakeLists.txt, "The architecture").
add_test(NAME core_layers
         COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-layers $<TARGET_FILE:headcal_core>
                 $<TARGET_FILE:headcal_sim> $<TARGET_FILE:headcal_cli>
                 $<TARGET_OBJECTS:headcald> $<TARGET_FILE:headcald_msg>
         COMMAND_EXPAND_LISTS)
set_tests_properties(core_layers PROPERTIES LABELS "unit" TIMEOUT 120)
