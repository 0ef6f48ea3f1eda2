# CAN tests on the real kernel CAN stack (vcan0, vcan1), through tests/vcan/run-in-vm: native
# vcan where the host kernel has it, a QEMU VM otherwise. Label: vcan.
add_executable(can_node can_node.c)
target_link_libraries(can_node PRIVATE headcal_sim)

add_executable(vcan_can_test vcan_can_test.c)
target_link_libraries(vcan_can_test PRIVATE headcal_sim PkgConfig::CHECK)

set(HEADCAL_RUN_IN_VM ${PROJECT_SOURCE_DIR}/tests/vcan/run-in-vm)

# One VM boot per part; CK_RUN_CASE picks the part of the suite.
foreach(part layer master enobufs)
  add_test(NAME vcan_can_${part}
           COMMAND ${HEADCAL_RUN_IN_VM} --timeout 1500 env CK_RUN_CASE=${part} CK_FORK=yes
                   CK_VERBOSITY=normal $<TARGET_FILE:vcan_can_test> $<TARGET_FILE:can_node>)
  set_tests_properties(vcan_can_${part} PROPERTIES LABELS "vcan;faults" TIMEOUT 1800
                       FIXTURES_REQUIRED vcan_cache)
endforeach()
