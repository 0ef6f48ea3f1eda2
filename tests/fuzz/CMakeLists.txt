# libFuzzer targets. Only with -DHEADCAL_FUZZ=ON and clang, in a build dir of their
# own: scripts/fuzz configures it (CC=clang CXX=clang++ -DHEADCAL_FUZZ=ON -DHEADCAL_SANITIZE=ON)
# and builds the target headcal_fuzz only. The core library and the generated LCM code get
# libFuzzer's coverage instrumentation here; HEADCAL_SANITIZE adds ASan + UBSan to everything.
if(NOT HEADCAL_FUZZ)
  return()
endif()
if(NOT CMAKE_C_COMPILER_ID STREQUAL "Clang" OR NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "HEADCAL_FUZZ needs clang: configure with CC=clang CXX=clang++")
endif()
if(NOT HEADCAL_SANITIZE)
  message(FATAL_ERROR "HEADCAL_FUZZ needs -DHEADCAL_SANITIZE=ON (ASan + UBSan find the bugs)")
endif()

# The code under test gets libFuzzer's coverage instrumentation; the fuzzer's own main does
# not. The targets link a C-only copy of the core (its C sources, no C++: Eigen and NLopt are
# the slow part of the build and nothing fuzzed reaches them; the linker takes only the
# objects the targets use). A module that starts to need C++ shows up as a link error here.
add_library(headcal_fuzz_core STATIC EXCLUDE_FROM_ALL ${HEADCAL_CORE_C_SOURCES})
target_include_directories(headcal_fuzz_core PUBLIC ${PROJECT_SOURCE_DIR}/include
                                                    ${PROJECT_BINARY_DIR}/include ${PROJECT_SOURCE_DIR}/src)
target_compile_options(headcal_fuzz_core PRIVATE -fsanitize=fuzzer-no-link)
target_link_libraries(headcal_fuzz_core PUBLIC headcal_lcmtypes PkgConfig::INIH PkgConfig::JSONC
                      PkgConfig::MODBUS PkgConfig::LCM PkgConfig::SYSTEMD PkgConfig::SODIUM
                      Threads::Threads m)
if(TARGET headcal_lcmtypes)
  target_compile_options(headcal_lcmtypes PRIVATE -fsanitize=fuzzer-no-link)
endif()

set(HEADCAL_FUZZ_TARGETS fuzz_ini fuzz_config fuzz_can_decode fuzz_canopen fuzz_sensor_decode
                         fuzz_lcm_command)
add_custom_target(headcal_fuzz)
foreach(name ${HEADCAL_FUZZ_TARGETS})
  add_executable(${name} ${name}.c)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${name} PRIVATE headcal_fuzz_core)
  add_dependencies(headcal_fuzz ${name})
  # Regression: every seed (and every crash reproducer added to the corpus) runs once.
  add_test(NAME ${name}_corpus
           COMMAND ${name} -runs=0 ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  set_tests_properties(${name}_corpus PROPERTIES LABELS "fuzz")
endforeach()
