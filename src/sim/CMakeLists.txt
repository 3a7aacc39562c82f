file(GLOB HAIRLOD_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(hairlod_sim ${HAIRLOD_SIM_SOURCES})
target_link_libraries(hairlod_sim PUBLIC hairlod_core PRIVATE hairlod_options TBB::tbb)
