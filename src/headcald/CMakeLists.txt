# headcald, the daemon: main.c wires it; daemon.c runs the poll loop, executes the cycle's
# actions and holds the LCM callbacks; daemon_control.c serves the operator's control socket
# (daemon_names.c names its peers off the loop);
# daemon_result.c computes, publishes and stores a
# result. headcald_msg is the translation between messages and the cycle (command intake,
# answers kept for resends, status words, reload decision): pure, so tests/test_daemon_msg.c
# links it without the daemon's I/O.
add_library(headcald_msg STATIC daemon_msg.c)
target_include_directories(headcald_msg PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(headcald_msg PUBLIC headcal_core)

add_executable(headcald main.c daemon.c daemon_control.c daemon_names.c daemon_result.c
                        daemon_verify.c)
target_link_libraries(headcald PRIVATE headcald_msg headcal_core)
install(TARGETS headcald DESTINATION ${CMAKE_INSTALL_SBINDIR}) # a daemon: sbin only
set_target_properties(headcald PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
