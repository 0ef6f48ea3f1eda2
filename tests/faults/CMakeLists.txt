# Fault tests against the running daemon, in a private network namespace with real
# LCM multicast on lo, like tests/daemon. Labels: faults, integration.
add_executable(test_lcm_faults test_lcm_faults.c)
target_link_libraries(test_lcm_faults PRIVATE headcal_test_harness)
add_dependencies(test_lcm_faults headcald headcal)
add_test(NAME lcm_faults
         COMMAND unshare -rn sh -c
                 "ip link set lo up && ip route add 224.0.0.0/4 dev lo && exec \"$0\""
                 $<TARGET_FILE:test_lcm_faults>)
set_tests_properties(lcm_faults PROPERTIES LABELS "faults;integration" TIMEOUT 300 ENVIRONMENT
                     "CK_VERBOSITY=normal;CK_DEFAULT_TIMEOUT=240;HEADCAL_BIN=$<TARGET_FILE:headcal>;HEADCALD_BIN=$<TARGET_FILE:headcald>;HEADCAL_SOURCE_DIR=${PROJECT_SOURCE_DIR};LCM_DEFAULT_URL=udpm://239.255.76.67:7667?ttl=0")

# SIGKILL of headcald at random moments of a calibration against the simulated cell, many
# times over (the harness makes its own network namespace, like tests/e2e).
add_executable(test_sigkill test_sigkill.c)
target_link_libraries(test_sigkill PRIVATE headcal_test_harness)
add_dependencies(test_sigkill headcald headcal)
add_test(NAME faults_sigkill COMMAND test_sigkill)
set_tests_properties(faults_sigkill PROPERTIES LABELS "faults;integration" TIMEOUT 900 ENVIRONMENT
                     "CK_VERBOSITY=normal;HEADCAL_SOURCE_DIR=${PROJECT_SOURCE_DIR};HEADCAL_BIN=$<TARGET_FILE:headcal>;HEADCALD_BIN=$<TARGET_FILE:headcald>")

# headcal start --wait and headcal verify when headcald is killed (and restarted) under them:
# the client notices, says what became of the calibration and exits 75 (headcal(1)).
add_executable(test_client_restart test_client_restart.c)
target_link_libraries(test_client_restart PRIVATE headcal_test_harness)
add_dependencies(test_client_restart headcald headcal)
add_test(NAME faults_client_restart COMMAND test_client_restart)
set_tests_properties(faults_client_restart PROPERTIES LABELS "faults;integration" TIMEOUT 300 ENVIRONMENT
                     "CK_VERBOSITY=normal;HEADCAL_SOURCE_DIR=${PROJECT_SOURCE_DIR};HEADCAL_BIN=$<TARGET_FILE:headcal>;HEADCALD_BIN=$<TARGET_FILE:headcald>")

# The watchdog while the acquisition thread stalls: the test stops that one thread with
# ptrace and reads the daemon's notify socket as systemd would (needs ptrace of its own child:
# root, or ptrace_scope 0).
# slow_nss: a getpwuid_r that waits (a slow LDAP), preloaded into headcald for the connect flood.
add_library(slow_nss MODULE slow_nss.c)
target_link_libraries(slow_nss PRIVATE ${CMAKE_DL_LIBS})
add_executable(test_watchdog test_watchdog.c)
target_link_libraries(test_watchdog PRIVATE headcal_test_harness)
add_dependencies(test_watchdog headcald headcal slow_nss)
add_test(NAME faults_watchdog COMMAND test_watchdog)
set_tests_properties(faults_watchdog PROPERTIES LABELS "faults;integration" TIMEOUT 300 ENVIRONMENT
                     "CK_VERBOSITY=normal;HEADCAL_SOURCE_DIR=${PROJECT_SOURCE_DIR};HEADCAL_BIN=$<TARGET_FILE:headcal>;HEADCALD_BIN=$<TARGET_FILE:headcald>;HEADCAL_SLOW_NSS=$<TARGET_FILE:slow_nss>")

# Motion, command, sensor and encoder faults against the running daemon, end to end: the test
# stands between headcald and the sim as the robot controller (LCM), a Modbus TCP relay and
# the encoder of q1 (CANopen), and injects the faults there.
add_executable(test_live_faults test_live_faults.c)
target_link_libraries(test_live_faults PRIVATE headcal_test_harness)
add_dependencies(test_live_faults headcald headcal)
add_test(NAME live_faults
         COMMAND unshare -rn sh -c
                 "ip link set lo up && ip route add 224.0.0.0/4 dev lo && exec \"$0\""
                 $<TARGET_FILE:test_live_faults>)
# Also security: it is the relay that answers the daemon's signed requests and checks that old
# and future answers are dropped and counted, and a probe that never reads back retracted stops
# everything (docs/security.md).
set_tests_properties(live_faults PROPERTIES LABELS "faults;integration;security" TIMEOUT 600 ENVIRONMENT
                     "CK_VERBOSITY=normal;CK_DEFAULT_TIMEOUT=240;HEADCAL_BIN=$<TARGET_FILE:headcal>;HEADCALD_BIN=$<TARGET_FILE:headcald>;HEADCAL_SOURCE_DIR=${PROJECT_SOURCE_DIR};LCM_DEFAULT_URL=udpm://239.255.76.67:7667?ttl=0")
