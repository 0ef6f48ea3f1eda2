# headcal, the command-line front end: main.c only wires the subcommands of headcal_cli.
add_library(headcal_cli STATIC
            cli_plan.c     # plan, map
            cli_accuracy.c # accuracy
            cli_sim.c      # sim
            cli_demo.c     # demo
            cli_lcm.c      # talking to headcald: commands and their answers, status
            cli_start.c    # start
            cli_control.c  # the control socket's client: start, abort, confirm
            cli_keygen.c   # keygen
            cli_status.c   # status
            cli_watch.c    # watch
            cli_results.c  # results, show
            cli_export.c   # export
            cli_replay.c   # replay
            cli_verify.c   # verify
            cli_history.c) # history
target_include_directories(headcal_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(headcal_cli PUBLIC headcal_sim headcal_core)

add_executable(headcal main.c)
target_link_libraries(headcal PRIVATE headcal_cli)
install(TARGETS headcal DESTINATION ${CMAKE_INSTALL_BINDIR})
# At the top of the build tree, as before the split: build/headcal is what the docs, the
# scripts and the harnesses run, and `headcal demo` finds headcald beside itself.
set_target_properties(headcal PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
