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
