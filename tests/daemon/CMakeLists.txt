# End to end: the real headcald against the real simulated cell (headcal sim), in a private
# network namespace with real LCM multicast on lo. Label: integration.
add_executable(test_daemon_e2e test_daemon_e2e.c)
target_link_libraries(test_daemon_e2e PRIVATE headcal_test_harness)
add_dependencies(test_daemon_e2e headcald headcal)
add_test(NAME daemon_e2e
         COMMAND unshare -rn sh -c
                 "ip link set lo up && ip route add 224.0.0.0/4 dev lo && exec \"$0\""
                 $<TARGET_FILE:test_daemon_e2e>)
set_tests_properties(daemon_e2e PROPERTIES LABELS "integration" TIMEOUT 600 ENVIRONMENT
                     "CK_VERBOSITY=normal;CK_DEFAULT_TIMEOUT=300;HEADCAL_BIN=$<TARGET_FILE:headcal>;HEADCALD_BIN=$<TARGET_FILE:headcald>;HEADCAL_SOURCE_DIR=${PROJECT_SOURCE_DIR};LCM_DEFAULT_URL=udpm://239.255.76.67:7667?ttl=0")
