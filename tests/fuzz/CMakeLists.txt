# libFuzzer targets (issue 7). Only with -DHEADCAL_FUZZ=ON and clang, in a build dir of their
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

# Coverage for the code under test, not for the fuzzer's own main.
foreach(t headcal_core headcal_lcmtypes)
  if(TARGET ${t})
    target_compile_options(${t} PRIVATE -fsanitize=fuzzer-no-link)
  endif()
endforeach()

set(HEADCAL_FUZZ_TARGETS fuzz_ini fuzz_config fuzz_can_decode fuzz_canopen fuzz_sensor_decode
                         fuzz_lcm_command)
add_custom_target(headcal_fuzz)
foreach(name ${HEADCAL_FUZZ_TARGETS})
  add_executable(${name} ${name}.c)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${name} PRIVATE headcal_core)
  add_dependencies(headcal_fuzz ${name})
  # Regression: every seed (and every crash reproducer added to the corpus) runs once.
  add_test(NAME ${name}_corpus
           COMMAND ${name} -runs=0 ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  set_tests_properties(${name}_corpus PROPERTIES LABELS "fuzz")
endforeach()
