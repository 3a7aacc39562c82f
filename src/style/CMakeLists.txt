file(GLOB HAIRLOD_STYLE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(hairlod_style ${HAIRLOD_STYLE_SOURCES})
target_link_libraries(hairlod_style PUBLIC hairlod_core PRIVATE hairlod_options)
