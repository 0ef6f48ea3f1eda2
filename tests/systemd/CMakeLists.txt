# headcald.service before installing: systemd-analyze verify is silent on a copy that runs the
# built headcald, and the offline exposure score is at most 3.0 (scripts/check-unit). After
# installing, scripts/ci-package checks the installed unit with its man pages.
find_program(SYSTEMD_ANALYZE systemd-analyze)
if(TARGET headcald AND SYSTEMD_ANALYZE)
  add_test(NAME systemd_unit
           COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-unit --build $<TARGET_FILE_DIR:headcald>
                   ${PROJECT_SOURCE_DIR}/systemd/headcald.service)
  set_tests_properties(systemd_unit PROPERTIES LABELS "systemd" TIMEOUT 120)
endif()

# headcal-verify.service (the periodic check's client, at most 3.0 too) and its timer.
if(TARGET headcal AND SYSTEMD_ANALYZE)
  add_test(NAME systemd_verify_unit
           COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-unit --build $<TARGET_FILE_DIR:headcal>
                   ${PROJECT_SOURCE_DIR}/systemd/headcal-verify.service)
  add_test(NAME systemd_verify_timer
           COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-unit --build $<TARGET_FILE_DIR:headcal>
                   ${PROJECT_SOURCE_DIR}/systemd/headcal-verify.timer)
  # ... against the tree's own headcald.service, not one the host may have installed
  add_test(NAME systemd_verify_host_unit_ignored
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/host-unit-ignored ${PROJECT_SOURCE_DIR}
                   $<TARGET_FILE_DIR:headcal>)
  set_tests_properties(systemd_verify_unit systemd_verify_timer systemd_verify_host_unit_ignored
                       PROPERTIES LABELS "systemd" TIMEOUT 120)
endif()
