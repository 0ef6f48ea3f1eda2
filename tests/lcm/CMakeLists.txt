# LCM message types seen from outside C: lcm-spy (through scripts/headcal-spy) must find every
# type declared in lcmtypes/ in the jar the build made.
if(HEADCAL_LCM_JAR)
  add_test(NAME lcm_spy_headless
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/spy-finds-types ${PROJECT_SOURCE_DIR}/scripts/headcal-spy
                   ${PROJECT_SOURCE_DIR}/lcmtypes)
  set_tests_properties(lcm_spy_headless PROPERTIES LABELS "lcm" TIMEOUT 120 ENVIRONMENT
                       "HEADCAL_LCMTYPES_JAR=${HEADCAL_LCM_JAR}")
endif()

# C encodes, Python decodes (Debian's python3: the one the package is for).
add_executable(lcm_encode_samples lcm_encode_samples.c)
target_link_libraries(lcm_encode_samples PRIVATE headcal_lcmtypes)
find_program(HEADCAL_DEBIAN_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(HEADCAL_DEBIAN_PYTHON3)
  add_test(NAME lcm_c_to_python
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/with-samples $<TARGET_FILE:lcm_encode_samples>
                   ${HEADCAL_DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/decode_samples.py @DIR@
                   ${PROJECT_SOURCE_DIR}/lcmtypes)
  set_tests_properties(lcm_c_to_python PROPERTIES LABELS "lcm" TIMEOUT 120 ENVIRONMENT
                       "PYTHONPATH=${PROJECT_BINARY_DIR}/lcmtypes/python")
endif()

# The controller-link kit in Python (headcal.link) against the vector the C suite checks.
if(HEADCAL_DEBIAN_PYTHON3)
  add_test(NAME lcm_link_python
           COMMAND ${HEADCAL_DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/link_check.py
                   ${CMAKE_CURRENT_SOURCE_DIR}/link-vector.json)
  set_tests_properties(lcm_link_python PROPERTIES LABELS "lcm;security" TIMEOUT 120 ENVIRONMENT
                       "PYTHONPATH=${PROJECT_BINARY_DIR}/lcmtypes/python")
  # The worked bridge of docs/bridge.md against the daemon's rules.
  add_test(NAME lcm_bridge_example
           COMMAND ${HEADCAL_DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/bridge_check.py
                   ${PROJECT_SOURCE_DIR}/examples)
  set_tests_properties(lcm_bridge_example PROPERTIES LABELS "lcm;security" TIMEOUT 120 ENVIRONMENT
                       "PYTHONPATH=${PROJECT_BINARY_DIR}/lcmtypes/python")
endif()

# C encodes, Java (the jar lcm-spy loads) decodes.
if(HEADCAL_LCM_JAR AND Java_JAVA_EXECUTABLE)
  set(samples joint_state_t sensor_reading_t cycle_status_t plan_t result_t command_t
              move_request_t move_status_t)
  add_test(NAME lcm_c_to_java
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/with-samples $<TARGET_FILE:lcm_encode_samples>
                   ${Java_JAVA_EXECUTABLE} -cp ${HEADCAL_LCM_JAR}:${HEADCAL_LCM_JAR_CLASSPATH}
                   ${CMAKE_CURRENT_SOURCE_DIR}/DecodeSamples.java @DIR@ ${samples})
  set_tests_properties(lcm_c_to_java PROPERTIES LABELS "lcm" TIMEOUT 120)
endif()
