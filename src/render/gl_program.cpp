#include "render/gl_program.h"

#include <string>
#include <vector>

#include "render/gl_context.h"
#include "render/shaders.h"

namespace hairlod::render {
namespace {

std::string firstLine(std::string log) {
  const auto end = log.find('\n');
  if (end != std::string::npos) log.resize(end);
  return log;
}

}  // namespace

GLuint linkProgram(const std::string& name, std::initializer_list<ShaderStage> stages) {
  const GLuint program = glCreateProgram();
  std::vector<GLuint> shaders;
  for (const ShaderStage& st : stages) {
    const std::string head = std::string("#version 450 core\n") + st.defines +
                             (st.type == GL_FRAGMENT_SHADER ? "#define FRAGMENT_STAGE\n" : "");
    const char* parts[] = {head.c_str(), shaders::k_common_glsl, "\n#line 1 1\n", st.source};
    const GLuint sh = glCreateShader(st.type);
    glShaderSource(sh, 4, parts, nullptr);
    glCompileShader(sh);
    GLint ok = 0;
    glGetShaderiv(sh, GL_COMPILE_STATUS, &ok);
    if (!ok) {
      GLint len = 0;
      glGetShaderiv(sh, GL_INFO_LOG_LENGTH, &len);
      std::string log(static_cast<std::size_t>(std::max(len, 1)), '\0');
      glGetShaderInfoLog(sh, len, nullptr, log.data());
      glDeleteShader(sh);
      for (GLuint s : shaders) glDeleteShader(s);
      glDeleteProgram(program);
      throw RenderError("shader " + name + ": " + firstLine(log.c_str()));
    }
    glAttachShader(program, sh);
    shaders.push_back(sh);
  }
  glLinkProgram(program);
  for (GLuint s : shaders) glDeleteShader(s);
  GLint ok = 0;
  glGetProgramiv(program, GL_LINK_STATUS, &ok);
  if (!ok) {
    GLint len = 0;
    glGetProgramiv(program, GL_INFO_LOG_LENGTH, &len);
    std::string log(static_cast<std::size_t>(std::max(len, 1)), '\0');
    glGetProgramInfoLog(program, len, nullptr, log.data());
    glDeleteProgram(program);
    throw RenderError("program " + name + ": " + firstLine(log.c_str()));
  }
  return program;
}

}  // namespace hairlod::render
