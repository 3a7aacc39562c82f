file(GLOB HAIRLOD_COLLIDE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(hairlod_collide ${HAIRLOD_COLLIDE_SOURCES})
# Swept-sphere volumes, the head and body hierarchy, the hair grid and the response: core only.
target_link_libraries(hairlod_collide PUBLIC hairlod_core PRIVATE hairlod_options TBB::tbb)
