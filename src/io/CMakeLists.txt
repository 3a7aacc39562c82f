file(GLOB HAIRLOD_IO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(hairlod_io ${HAIRLOD_IO_SOURCES})
target_link_libraries(hairlod_io PUBLIC hairlod_core
  PRIVATE hairlod_options nlohmann_json::nlohmann_json tinyobjloader::tinyobjloader fmt::fmt
    PkgConfig::STB)
