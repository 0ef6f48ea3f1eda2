# headcald, the daemon: main.c wires it; daemon.c runs the poll loop and executes the cycle's
# actions; daemon_result.c computes, publishes and stores a result.
add_executable(headcald main.c daemon.c daemon_result.c)
target_link_libraries(headcald PRIVATE headcal_core)
install(TARGETS headcald DESTINATION ${CMAKE_INSTALL_SBINDIR}) # a daemon: sbin only
set_target_properties(headcald PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
