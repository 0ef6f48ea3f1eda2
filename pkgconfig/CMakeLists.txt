# For integrators (libheadcal-dev): the public headers, the static core library with the
# message types it links, and headcal.pc. Both libraries are static only, so headcal.pc lists
# their dependencies under Requires: plain `pkg-config --cflags --libs headcal` links.
configure_file(headcal.pc.in ${CMAKE_CURRENT_BINARY_DIR}/headcal.pc @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/headcal.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
install(TARGETS headcal_core ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})

# The public API, an explicit list: kinematics and planner, evaluation and accuracy, the config
# file and every section's struct it holds, errors, the controller-link kit. Each compiles on its own
# (debian/tests/installed includes every one); the core's other headers stay in src/.
set(HEADCAL_PUBLIC_HEADERS
    hc_error.h    # first error kept with file:line
    hc_ini.h      # the config file's lines, for the section parsers
    hc_robot.h    # the robot model: joints, limits, tool, kinematics kind
    hc_kin.h      # forward kinematics, Jacobians, the axis-error metrics
    hc_plan.h     # the planner: optimal and worst stations under limits and margins
    hc_plan_out.h # the plan as text, JSON, map and plot
    hc_eval.h     # from readings to the head offset and the registrations
    hc_accuracy.h # the Monte Carlo accuracy predictor
    hc_config.h   # the whole config file
    hc_can_cfg.h  # [can], [encoder]
    hc_encoder.h  # one encoder's values and their decoding
    hc_sensor.h   # [modbus], [sensor], and the sensors' register decoding
    hc_cycle_cfg.h  # [cycle], [motion]
    hc_daemon_cfg.h # [daemon], [lcm], channel names
    hc_sim_cfg.h    # [sim]
    hc_link.h       # the authenticated robot-controller link: keys, tags, freshness
    hc_export.h     # [export]: the tool frame in the controllers' conventions
    hc_verify_cfg.h) # [verify]: headcal verify and history
list(TRANSFORM HEADCAL_PUBLIC_HEADERS PREPEND ${PROJECT_SOURCE_DIR}/include/headcal/)
install(FILES ${HEADCAL_PUBLIC_HEADERS} ${PROJECT_BINARY_DIR}/include/headcal/hc_paths.h
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/headcal)
