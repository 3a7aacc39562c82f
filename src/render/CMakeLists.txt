# hairlod_render: the API-free draw list and the OpenGL backend (EGL headless).
# GL and EGL headers appear only in this folder (and the app).
file(GLOB HAIRLOD_RENDER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
file(GLOB HAIRLOD_SHADERS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/shaders/*.glsl
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/*.vert ${CMAKE_CURRENT_SOURCE_DIR}/shaders/*.geom
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/*.frag ${CMAKE_CURRENT_SOURCE_DIR}/shaders/*.comp)

# shaders are embedded at build time into a generated header, so nothing is read from the
# source tree at run time; editing a shader regenerates it
set(HAIRLOD_SHADER_HEADER ${CMAKE_CURRENT_BINARY_DIR}/generated/render/shaders.h)
add_custom_command(OUTPUT ${HAIRLOD_SHADER_HEADER}
  COMMAND ${CMAKE_COMMAND} -DOUT=${HAIRLOD_SHADER_HEADER} "-DSOURCES=${HAIRLOD_SHADERS}"
    -P ${PROJECT_SOURCE_DIR}/cmake/EmbedShaders.cmake
  DEPENDS ${HAIRLOD_SHADERS} ${PROJECT_SOURCE_DIR}/cmake/EmbedShaders.cmake
  COMMENT "Embedding shaders" VERBATIM)

add_library(hairlod_render ${HAIRLOD_RENDER_SOURCES} ${HAIRLOD_SHADER_HEADER})
target_include_directories(hairlod_render PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(hairlod_render PUBLIC hairlod_core hairlod_geom hairlod_lod
  PRIVATE hairlod_options PkgConfig::EPOXY OpenGL::EGL OpenGL::OpenGL TBB::tbb)
