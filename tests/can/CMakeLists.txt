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

# The master against nodes of an independent CANopen stack (python-canopen, which
# scripts/setup installs in its test environment), and the simulated nodes against a
# python-canopen master reading them through their EDS: tests/can/canopen_peers.py.
add_executable(co_master co_master.c)
target_link_libraries(co_master PRIVATE headcal_core)
set(HEADCAL_TEST_PYTHON /opt/headcal-test/venv/bin/python3
    CACHE FILEPATH "A python3 with python-canopen (scripts/setup makes it)")
add_test(NAME vcan_canopen_master
         COMMAND ${HEADCAL_RUN_IN_VM} --timeout 600 ${HEADCAL_TEST_PYTHON}
                 ${CMAKE_CURRENT_SOURCE_DIR}/canopen_peers.py master
                 $<TARGET_FILE:co_master>)
add_test(NAME vcan_canopen_nodes
         COMMAND ${HEADCAL_RUN_IN_VM} --timeout 600 ${HEADCAL_TEST_PYTHON}
                 ${CMAKE_CURRENT_SOURCE_DIR}/canopen_peers.py nodes
                 $<TARGET_FILE:can_node> ${PROJECT_BINARY_DIR}/src/sim)
set_tests_properties(vcan_canopen_master vcan_canopen_nodes PROPERTIES LABELS vcan TIMEOUT 700
                     FIXTURES_REQUIRED vcan_cache)

# headcald against those nodes when they power-cycle: it configures them again
# (canopen_peers.py reboot).
add_test(NAME vcan_canopen_reboot
         COMMAND ${HEADCAL_RUN_IN_VM} --timeout 600 ${HEADCAL_TEST_PYTHON}
                 ${CMAKE_CURRENT_SOURCE_DIR}/canopen_peers.py reboot $<TARGET_FILE:headcald>)
set_tests_properties(vcan_canopen_reboot PROPERTIES LABELS vcan TIMEOUT 700
                     FIXTURES_REQUIRED vcan_cache)
