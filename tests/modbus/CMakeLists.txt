# Modbus against real peers: pymodbus (TCP, and RTU over a socat pty pair), mbpoll, and our
# own simulated sensor. Label: modbus. Every peer binds port 0 and reports the port it got,
# so these tests run side by side with each other and with other suites.
add_library(modbus_peer STATIC peer.c)
target_link_libraries(modbus_peer PUBLIC headcal_sim PkgConfig::CHECK)

foreach(name test_modbus_pymodbus test_modbus_server)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${name}.c)
    add_executable(${name} ${name}.c)
    target_link_libraries(${name} PRIVATE modbus_peer)
    add_test(NAME ${name} COMMAND ${name})
    set_tests_properties(${name} PROPERTIES LABELS "modbus;faults" TIMEOUT 300 ENVIRONMENT
                         "CK_VERBOSITY=normal;CK_FORK=yes;HEADCAL_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  endif()
endforeach()

# The simulated sensor as a program (for trying a config with mbpoll or the daemon), and its
# test driven by mbpoll from a Python script.
add_executable(modbus_sensor_sim modbus_sensor_sim.c)
target_link_libraries(modbus_sensor_sim PRIVATE headcal_sim)
add_test(NAME test_sensor_sim COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_sensor_sim.py
         $<TARGET_FILE:modbus_sensor_sim>)
set_tests_properties(test_sensor_sim PROPERTIES LABELS "modbus" TIMEOUT 120)
