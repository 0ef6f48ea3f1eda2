# Trusted control against the running daemon and simulated cell (docs/security.md): one ctest
# entry per case of the threat model, each in its own private network namespace (the harness
# makes it; root: other users, veth). Label: security.
add_executable(test_security test_security.c)
target_link_libraries(test_security PRIVATE headcal_test_harness)
add_dependencies(test_security headcal headcald)
foreach(case control control_hold lcm lcm_abort link replay stop_replay stop_urgent undelivered key)
  add_test(NAME security_${case} COMMAND test_security)
  set_tests_properties(
    security_${case}
    PROPERTIES LABELS "security" TIMEOUT 600
               ENVIRONMENT
               "CK_RUN_CASE=${case};CK_VERBOSITY=normal;CK_DEFAULT_TIMEOUT=500;HEADCAL_SOURCE_DIR=${PROJECT_SOURCE_DIR};HEADCAL_BIN=$<TARGET_FILE:headcal>;HEADCALD_BIN=$<TARGET_FILE:headcald>")
endforeach()

# debian/headcal.postinst's key migration on the host (stand-ins for the system it asks): every
# key a site on the previous release may have ends root:headcald 0640.
add_test(NAME security_postinst_key COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/postinst-key
                                            ${PROJECT_SOURCE_DIR})
set_tests_properties(security_postinst_key PROPERTIES LABELS "security" TIMEOUT 60)
