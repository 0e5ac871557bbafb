# What every executable shares (hmr/process/*.hpp): the command line (options, --help, errors),
# stop signals, systemd's notifications and journald's log priorities. HMR_DATA_DIR, the shipped
# configs and maps the executables default to, comes with it.
add_library(hmr_process STATIC src/command_line.cpp src/dds_security_option.cpp src/stop_signals.cpp src/memory.cpp
            src/service_manager.cpp)
add_library(hmr::process ALIAS hmr_process)
target_include_directories(hmr_process PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_definitions(hmr_process PUBLIC HMR_DATA_DIR="${HMR_DATA_DIR}")
find_package(Threads REQUIRED)
target_link_libraries(hmr_process PUBLIC Threads::Threads)
hmr_warnings(hmr_process)
