#pragma once
// GLSL programs from the shaders embedded at build time (src/render/shaders, see
// cmake/EmbedShaders.cmake): each stage is `#version 450 core`, the stage's defines,
// common.glsl, then the stage's own file.

#include <epoxy/gl.h>

#include <initializer_list>
#include <string>

namespace hairlod::render {

struct ShaderStage {
  GLenum type;  // GL_VERTEX_SHADER, GL_GEOMETRY_SHADER, GL_FRAGMENT_SHADER, GL_COMPUTE_SHADER
  const char* source;   // an embedded shader (render/shaders.h)
  const char* defines;  // e.g. "#define SHADOW_PASS\n", or ""
};

/// Compiles and links; throws RenderError naming `name` and the driver's first log line.
GLuint linkProgram(const std::string& name, std::initializer_list<ShaderStage> stages);

}  // namespace hairlod::render
