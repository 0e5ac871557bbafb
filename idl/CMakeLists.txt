# The DDS types: idlc turns hmr_fleet.idl into C (the structs and their topic descriptors),
# compiled once here into hmr_idl. Only common/dds/src includes the generated header; everything
# else uses the hmr::msg types of common/messages/include/hmr/msg/messages.hpp.
# Extensibility is final (idlc's current default, made explicit): every process of the fleet is
# built from this one file, and final types carry no XCDR2 member headers.
idlc_generate(TARGET hmr_idl_generated FILES hmr_fleet.idl DEFAULT_EXTENSIBILITY final)

add_library(hmr_idl STATIC)
# hmr_idl_generated is an INTERFACE library carrying the generated sources: linking it here
# compiles them into hmr_idl and nowhere else.
target_link_libraries(hmr_idl PRIVATE hmr_idl_generated PUBLIC CycloneDDS::ddsc)
target_include_directories(hmr_idl PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
