# headcal_core: the core library every program and test links. Groups, as in linuxptp's
# makefile and chrony's Makefile.in: each list is one concern; the folder stays flat.

# What the other groups share: the clocks and the arithmetic of absolute deadlines, and the
# seeded generator the predictor and the simulated cell draw from.
set(HEADCAL_BASE_SOURCES clock.c rng.c)

# Kinematics, the axis-error planner and the measurement evaluation (C++17: Eigen, NLopt,
# behind extern "C" functions that never throw), and their outputs.
set(HEADCAL_KIN_SOURCES kin_robot.cpp kin_scara.cpp kin_dh.cpp kin_error.cpp robot_cfg.c)
set(HEADCAL_PLAN_SOURCES plan.c plan_scara.cpp plan_chain.cpp plan_out.c plan_plot.c)
set(HEADCAL_EVAL_SOURCES eval.c accuracy.c accuracy_cfg.c accuracy_out.c)
# The calibrated tool frame in the controllers' conventions ([export]), and re-solving a
# stored calibration from its readings.
list(APPEND HEADCAL_EVAL_SOURCES export.c export_cfg.c replay.c)
# The solve's input from a cycle's record: headcald's and headcal replay's one builder.
list(APPEND HEADCAL_EVAL_SOURCES eval_input.c)

# The config file: one table-driven parser per module's sections, read in one pass by
# config.c. sim_cfg.c is the [sim] sections' schema: part of the file format every program
# validates (the simulated cell that runs them is src/sim/).
set(HEADCAL_CONFIG_SOURCES ini.c config.c cycle_cfg.c daemon_cfg.c sensor_cfg.c can_cfg.c
                           sim_cfg.c error.c log.c verify_cfg.c)

# Field I/O: CAN behind two backends (SocketCAN, a local bus for kernels without CAN), the
# encoders' decoding, the CANopen master and its frames, the real-time acquisition thread,
# the Modbus sensors (libmodbus on a bus thread) and their decoding.
set(HEADCAL_IO_SOURCES can.c can_socketcan.c can_local.c encoder.c canopen_frame.c canopen.c
                       co_reconf.c acq.c modbus.c sensor_decode.c)

# The measurement cycle (a pure state machine), the result store, LCM publishing off the
# event loop and checked decoding of what comes in.
set(HEADCAL_CYCLE_SOURCES cycle.c store.c lcmpub.c lcm_check.c history.c)

# The authenticated link to the robot controller (HMAC-SHA256 through libsodium).
set(HEADCAL_LINK_SOURCES link.c)

# The operator's control socket: its protocol, the listening socket and the client.
set(HEADCAL_CONTROL_SOURCES control.c)

add_library(headcal_core STATIC ${HEADCAL_BASE_SOURCES} ${HEADCAL_KIN_SOURCES} ${HEADCAL_PLAN_SOURCES}
                                ${HEADCAL_EVAL_SOURCES} ${HEADCAL_CONFIG_SOURCES}
                                ${HEADCAL_IO_SOURCES} ${HEADCAL_CYCLE_SOURCES}
                                ${HEADCAL_LINK_SOURCES} ${HEADCAL_CONTROL_SOURCES})
# include/ holds the public headers; src/ the core's own module headers (hc_cycle.h, hc_can.h,
# ...), which the programs and tests in this tree use too but libheadcal-dev does not ship.
target_include_directories(
  headcal_core PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
                      $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
                      $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
                      $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(headcal_core PUBLIC Eigen3::Eigen NLopt::nlopt PkgConfig::INIH
                      PkgConfig::JSONC PkgConfig::MODBUS PkgConfig::LCM PkgConfig::SYSTEMD
                      PkgConfig::PLPLOT PkgConfig::SODIUM headcal_lcmtypes Threads::Threads m)
set_target_properties(headcal_core PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The C sources alone, for builds that leave the C++ part out (the fuzz targets).
set(HEADCAL_CORE_C_SOURCES)
foreach(src ${HEADCAL_BASE_SOURCES} ${HEADCAL_CONFIG_SOURCES} ${HEADCAL_IO_SOURCES} ${HEADCAL_CYCLE_SOURCES} ${HEADCAL_LINK_SOURCES}
            ${HEADCAL_CONTROL_SOURCES}
            ${HEADCAL_KIN_SOURCES} ${HEADCAL_PLAN_SOURCES} ${HEADCAL_EVAL_SOURCES})
  if(src MATCHES "\\.c$")
    list(APPEND HEADCAL_CORE_C_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/${src})
  endif()
endforeach()
set(HEADCAL_CORE_C_SOURCES ${HEADCAL_CORE_C_SOURCES} PARENT_SCOPE)
