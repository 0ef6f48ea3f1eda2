# Benchmarks: each bench_*.c is one program; bench/README.md indexes them with their method
# and figures. Built with the tree, never run by ctest.
foreach(name bench_plan bench_plan_scara bench_accuracy)
  add_executable(${name} ${name}.c)
  target_link_libraries(${name} PRIVATE headcal_core)
endforeach()
# These drive the simulated cell's nodes, gauges or whole sessions.
foreach(name bench_can bench_modbus bench_calibration)
  add_executable(${name} ${name}.c)
  target_link_libraries(${name} PRIVATE headcal_sim)
endforeach()
