# SocketCAN on the real kernel CAN stack (ctest label vcan). tests/vcan/run-in-vm runs a command
# where vcan0 and vcan1 exist: natively in a private network namespace when the host kernel has
# vcan, otherwise in a QEMU VM booting Debian's stock kernel (docs/vcan.md).
#
# Other folders register their vcan tests like this (the fixture builds the VM cache once):
#   add_test(NAME can_x COMMAND ${PROJECT_SOURCE_DIR}/tests/vcan/run-in-vm --timeout 600
#                               $<TARGET_FILE:t> ARGS)
#   set_tests_properties(can_x PROPERTIES LABELS vcan FIXTURES_REQUIRED vcan_cache TIMEOUT 700)
# The path, not a variable of this folder: tests/can is added before tests/vcan.
set(HEADCAL_VCAN_RUN ${CMAKE_CURRENT_SOURCE_DIR}/run-in-vm)

add_executable(vcan_smoke vcan_smoke.c)

add_test(NAME vcan_cache COMMAND ${HEADCAL_VCAN_RUN} --prepare)
set_tests_properties(vcan_cache PROPERTIES LABELS vcan FIXTURES_SETUP vcan_cache TIMEOUT 900)

# The kernel stack itself: echo, filters, timestamps, drop accounting, isolation.
add_test(NAME vcan_smoke COMMAND ${HEADCAL_VCAN_RUN} --timeout 600 $<TARGET_FILE:vcan_smoke>
                                 selftest vcan0 vcan1)
# Independent peers: can-utils' candump and cansend against the same frames.
add_test(NAME vcan_canutils COMMAND ${HEADCAL_VCAN_RUN} --timeout 600 /bin/sh
                                    ${CMAKE_CURRENT_SOURCE_DIR}/canutils-check
                                    $<TARGET_FILE:vcan_smoke> vcan1)
# The harness itself: exit status, environment, directory, stdout/stderr, shares, interfaces.
add_test(NAME vcan_harness COMMAND /bin/sh ${CMAKE_CURRENT_SOURCE_DIR}/harness-check ${HEADCAL_VCAN_RUN})
set_tests_properties(vcan_smoke vcan_canutils vcan_harness PROPERTIES
                     LABELS vcan FIXTURES_REQUIRED vcan_cache TIMEOUT 700)
