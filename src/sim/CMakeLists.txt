# headcal_sim: the simulated cell `headcal sim` runs, and what the demo and the end-to-end
# tests start it with. It speaks the real frames, registers and messages through the core's
# codecs; the core never calls into it.
add_library(headcal_sim STATIC
            sim_model.c     # pure models: motion profile, contact, random numbers
            sim_robot.c     # the robot: true geometry, per-move errors, overshoot, settling
            canopen_node.c  # a CiA 301/406 encoder node on the CAN bus
            sensor_server.c # a Modbus TCP displacement gauge
            sim_truth.c     # the ground truth file
            sim.c           # the cell: nodes, gauges and the LCM controller in one loop
            sim_proc.c      # child processes that say when they are ready; a private netns
            sim_session.c)  # the cell and headcald together (demo, e2e tests)
target_include_directories(headcal_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(headcal_sim PUBLIC headcal_core)

# The simulated encoder's EDS files, written from the node's object dictionary (one source),
# installed for CANopen tools in /usr/share/headcal/ (docs/can.md).
add_executable(headcal_eds canopen_eds.c)
target_link_libraries(headcal_eds PRIVATE headcal_sim)
set(HEADCAL_EDS_FILES ${CMAKE_CURRENT_BINARY_DIR}/headcal-encoder-rotary.eds
                      ${CMAKE_CURRENT_BINARY_DIR}/headcal-encoder-linear.eds)
add_custom_command(OUTPUT ${HEADCAL_EDS_FILES} COMMAND headcal_eds ${CMAKE_CURRENT_BINARY_DIR}
                   DEPENDS headcal_eds COMMENT "EDS files of the simulated encoder")
add_custom_target(headcal_eds_files ALL DEPENDS ${HEADCAL_EDS_FILES})
install(FILES ${HEADCAL_EDS_FILES} DESTINATION ${CMAKE_INSTALL_DATADIR}/headcal)
