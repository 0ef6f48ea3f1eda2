# LCM message types seen from outside C: lcm-spy (through scripts/headcal-spy) must find every
# type declared in lcmtypes/ in the jar the build made.
if(HEADCAL_LCM_JAR)
  add_test(NAME lcm_spy_headless
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/spy-finds-types ${PROJECT_SOURCE_DIR}/scripts/headcal-spy
                   ${PROJECT_SOURCE_DIR}/lcmtypes)
  set_tests_properties(lcm_spy_headless PROPERTIES LABELS "lcm" ENVIRONMENT
                       "HEADCAL_LCMTYPES_JAR=${HEADCAL_LCM_JAR}")
endif()
