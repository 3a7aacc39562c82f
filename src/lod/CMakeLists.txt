file(GLOB HAIRLOD_LOD_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(hairlod_lod ${HAIRLOD_LOD_SOURCES})
target_link_libraries(hairlod_lod PUBLIC hairlod_core hairlod_geom TBB::tbb PRIVATE hairlod_options)
