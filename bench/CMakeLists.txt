# Benchmarks: each bench_*.c is one program; bench/README.md indexes them with their method
# and figures. Built with the tree, never run by ctest. They land at the top of the build tree
# (build/bench_plan, ...), where the commands in bench/*.md run them.
foreach(name bench_plan bench_accuracy)
  add_executable(${name} ${name}.c)
  target_link_libraries(${name} PRIVATE headcal_core)
endforeach()
# These drive the simulated cell's nodes, gauges or whole sessions.
foreach(name bench_can bench_modbus bench_calibration bench_control)
  add_executable(${name} ${name}.c)
  target_link_libraries(${name} PRIVATE headcal_sim)
endforeach()
# The cost of handing work to another thread and back, alone (bench/modbus.md).
add_executable(bench_handover bench_handover.c)
target_link_libraries(bench_handover PRIVATE Threads::Threads)
set_target_properties(bench_plan bench_accuracy bench_can bench_modbus bench_calibration bench_control
                      bench_handover PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
# bench_calibration and bench_control start this build's headcal (the simulated cell) and
# headcald.
foreach(name bench_calibration bench_control)
  target_compile_definitions(${name} PRIVATE HEADCAL_BENCH_HEADCAL="$<TARGET_FILE:headcal>"
                                             HEADCAL_BENCH_HEADCALD="$<TARGET_FILE:headcald>")
  add_dependencies(${name} headcal headcald)
endforeach()
# Optional: the position Jacobian against Pinocchio's (bench/planner.md). Pinocchio's header
# and library are looked for on CMAKE_PREFIX_PATH (e.g. the cmeel.prefix of PyPI's `pin`;
# its CMake package would insist on every optional dependency of its own); it is no dependency
# of the product, and without it this bench is simply not built.
find_path(PINOCCHIO_INCLUDE_DIR pinocchio/multibody.hpp)
find_library(PINOCCHIO_LIBRARY pinocchio_default)
if(PINOCCHIO_INCLUDE_DIR AND PINOCCHIO_LIBRARY)
  add_executable(bench_jacobian bench_jacobian.cpp)
  target_include_directories(bench_jacobian SYSTEM PRIVATE ${PINOCCHIO_INCLUDE_DIR})
  target_link_libraries(bench_jacobian PRIVATE headcal_core ${PINOCCHIO_LIBRARY})
  target_compile_definitions(bench_jacobian PRIVATE BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS
                             BOOST_MPL_LIMIT_LIST_SIZE=30 BOOST_MPL_LIMIT_VECTOR_SIZE=30)
  get_filename_component(pinocchio_libdir ${PINOCCHIO_LIBRARY} DIRECTORY)
  set_target_properties(bench_jacobian PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}
                        BUILD_RPATH ${pinocchio_libdir})
  message(STATUS "bench_jacobian: Pinocchio found (${PINOCCHIO_LIBRARY})")
else()
  message(STATUS "bench_jacobian: Pinocchio not found, not built (optional)")
endif()
# bench_scale: N simulated cells, each headcald + headcal sim in its own network namespace,
# calibrating at once against a lone one (bench/scale.md).
add_executable(bench_scale bench_scale.c)
target_link_libraries(bench_scale PRIVATE headcal_sim)
set_target_properties(bench_scale PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_compile_definitions(bench_scale PRIVATE HEADCAL_BENCH_HEADCAL="$<TARGET_FILE:headcal>"
                                               HEADCAL_BENCH_HEADCALD="$<TARGET_FILE:headcald>")
add_dependencies(bench_scale headcal headcald)
