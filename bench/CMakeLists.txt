# Benchmarks: each bench_*.c is one program; bench/README.md indexes them with their method
# and figures. Built with the tree, never run by ctest. They land at the top of the build tree
# (build/bench_plan, ...), where the commands in bench/*.md run them.
foreach(name bench_plan bench_accuracy)
  add_executable(${name} ${name}.c)
  target_link_libraries(${name} PRIVATE headcal_core)
endforeach()
# These drive the simulated cell's nodes, gauges or whole sessions.
foreach(name bench_can bench_modbus bench_calibration)
  add_executable(${name} ${name}.c)
  target_link_libraries(${name} PRIVATE headcal_sim)
endforeach()
set_target_properties(bench_plan bench_accuracy bench_can bench_modbus bench_calibration
                      PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
# bench_calibration starts this build's headcal (the simulated cell) and headcald.
target_compile_definitions(bench_calibration PRIVATE
                           HEADCAL_BENCH_HEADCAL="$<TARGET_FILE:headcal>"
                           HEADCAL_BENCH_HEADCALD="$<TARGET_FILE:headcald>")
add_dependencies(bench_calibration headcal headcald)
