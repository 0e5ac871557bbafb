# The DDS transport (hmr/dds/*.hpp): RAII owners over Cyclone DDS, the conversion of every
# hmr::msg type to the C type idlc generates, topic names and QoS, the fleet clock. Cyclone and
# the generated types stay private: the headers are pure C++.
add_library(hmr_dds STATIC
  src/wire.cpp
  src/entities.cpp
  src/topics.cpp
)
add_library(hmr::dds ALIAS hmr_dds)
target_include_directories(hmr_dds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hmr_dds PUBLIC hmr::messages PRIVATE hmr_idl CycloneDDS::ddsc)
hmr_warnings(hmr_dds)
# Cyclone's DDS Security plugins, loaded by full path: Debian's libddsc0debian keeps them in a
# folder of their own, off the loader's search path.
find_path(HMR_DDS_SECURITY_PLUGIN_DIR libdds_security_auth.so
          PATHS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/libddsc0debian /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE} NO_DEFAULT_PATH
          DOC "Folder of Cyclone DDS's security plugins (libdds_security_auth.so)")
if(NOT HMR_DDS_SECURITY_PLUGIN_DIR)
  message(FATAL_ERROR "Cyclone DDS's security plugins (libdds_security_auth.so) are not installed (libddsc0debian)")
endif()
target_compile_definitions(hmr_dds PRIVATE HMR_DDS_SECURITY_PLUGIN_DIR="${HMR_DDS_SECURITY_PLUGIN_DIR}")
