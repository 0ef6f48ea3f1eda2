# LCM message types seen from outside C: lcm-spy (through scripts/headcal-spy) must find every
# type declared in lcmtypes/ in the jar the build made.
if(HEADCAL_LCM_JAR)
  add_test(NAME lcm_spy_headless
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/spy-finds-types ${PROJECT_SOURCE_DIR}/scripts/headcal-spy
                   ${PROJECT_SOURCE_DIR}/lcmtypes)
  set_tests_properties(lcm_spy_headless PROPERTIES LABELS "lcm" ENVIRONMENT
                       "HEADCAL_LCMTYPES_JAR=${HEADCAL_LCM_JAR}")
endif()

# C encodes, Python decodes (Debian's python3: the one the package is for).
add_executable(lcm_encode_samples lcm_encode_samples.c)
target_link_libraries(lcm_encode_samples PRIVATE headcal_lcmtypes)
find_program(HEADCAL_DEBIAN_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(HEADCAL_DEBIAN_PYTHON3)
  add_test(NAME lcm_c_to_python
           COMMAND sh -c "d=$(mktemp -d) && trap 'rm -rf $d' EXIT && \"$0\" \"$d\" && \"$1\" \"$2\" \"$d\" \"$3\""
                   $<TARGET_FILE:lcm_encode_samples> ${HEADCAL_DEBIAN_PYTHON3}
                   ${CMAKE_CURRENT_SOURCE_DIR}/decode_samples.py ${PROJECT_SOURCE_DIR}/lcmtypes)
  set_tests_properties(lcm_c_to_python PROPERTIES LABELS "lcm" ENVIRONMENT
                       "PYTHONPATH=${PROJECT_BINARY_DIR}/lcmtypes/python")
endif()
