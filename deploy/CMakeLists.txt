# Installing the fleet on a robot or a server: `cmake --install build` puts the executables in
# bin/, configs, maps and Cyclone DDS configs in share/hmr-fleet/, and the systemd units in
# lib/systemd/system/ (docs/deployment.md). Components, for installing part of a build:
# `fleet` (the processes, hmr_sim, hmr_map, the shared data, the bench-certificate script: all
# the container image needs, deploy/docker/Dockerfile), `launcher` (hmr_fleet), `systemd` (the
# units and their env file), `docs` (the documents the units name; the image's build context has
# no docs, .dockerignore).
include(GNUInstallDirs)
set(HMR_INSTALL_BIN_DIR "${CMAKE_INSTALL_FULL_BINDIR}")
set(HMR_INSTALL_DATA_DIR "${CMAKE_INSTALL_FULL_DATADIR}/hmr-fleet")
set(HMR_INSTALL_DOC_DIR "${CMAKE_INSTALL_FULL_DATADIR}/doc/hmr-fleet")
set(HMR_SYSTEMD_UNIT_DIR "${CMAKE_INSTALL_PREFIX}/lib/systemd/system" CACHE PATH "Where the systemd units go")

install(TARGETS robot_agent request_server hmrctl sim_world hmr_load hmr_sim hmr_map
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT fleet)
install(TARGETS hmr_fleet RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT launcher)
install(DIRECTORY config maps cyclonedds web DESTINATION ${CMAKE_INSTALL_DATADIR}/hmr-fleet COMPONENT fleet)
# The bench CA and server certificate for request_server's HTTPS (systemd and the container image).
install(PROGRAMS tls/make-bench-certs.sh DESTINATION ${CMAKE_INSTALL_DATADIR}/hmr-fleet COMPONENT fleet)
install(PROGRAMS dds-security/make-fleet-credentials.sh DESTINATION ${CMAKE_INSTALL_DATADIR}/hmr-fleet/dds-security
        COMPONENT fleet)
# The documents the units' Documentation= lines and the processes' --help point to.
install(FILES ${PROJECT_SOURCE_DIR}/docs/deployment.md ${PROJECT_SOURCE_DIR}/docs/http_api.md
              ${PROJECT_SOURCE_DIR}/docs/architecture.md ${PROJECT_SOURCE_DIR}/docs/protocol.md
              ${PROJECT_SOURCE_DIR}/docs/world.md ${PROJECT_SOURCE_DIR}/docs/security.md
              ${PROJECT_SOURCE_DIR}/docs/operations.md
        DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/hmr-fleet COMPONENT docs)

# The units name the installed paths, so they are written at configure time.
foreach(unit hmr-robot-agent@.service hmr-request-server.service hmr-sim-world.service hmr-fleet.env)
  configure_file(systemd/${unit}.in ${CMAKE_CURRENT_BINARY_DIR}/systemd/${unit} @ONLY)
endforeach()
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/systemd/hmr-robot-agent@.service
              ${CMAKE_CURRENT_BINARY_DIR}/systemd/hmr-request-server.service
              ${CMAKE_CURRENT_BINARY_DIR}/systemd/hmr-sim-world.service
              systemd/hmr-fleet.target
        DESTINATION ${HMR_SYSTEMD_UNIT_DIR} COMPONENT systemd)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/systemd/hmr-fleet.env DESTINATION ${CMAKE_INSTALL_DATADIR}/hmr-fleet
        COMPONENT systemd)
