file(GLOB HAIRLOD_GEOM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(hairlod_geom ${HAIRLOD_GEOM_SOURCES})
# OpenSubdiv is private: surface.h exposes only plain arrays.
target_link_libraries(hairlod_geom PUBLIC hairlod_core PRIVATE hairlod_options OpenSubdiv::osdCPU)
