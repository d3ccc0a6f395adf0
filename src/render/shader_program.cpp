#include "meshreel/render/shader_program.h"

#include <algorithm>
#include <fstream>
#include <sstream>
#include <utility>

#include <glm/gtc/type_ptr.hpp>

#include "gl.h"

namespace meshreel::render {

namespace {

Expected<std::string> read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{path + ": cannot open shader file"};
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

Expected<GLuint> compile(GLenum stage, const std::string& source, const std::string& label) {
  GLuint shader = glCreateShader(stage);
  const char* text = source.c_str();
  glShaderSource(shader, 1, &text, nullptr);
  glCompileShader(shader);
  GLint ok = GL_FALSE;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (ok != GL_TRUE) {
    GLint length = 0;
    glGetShaderiv(shader, GL_INFO_LOG_LENGTH, &length);
    std::string log(static_cast<size_t>(std::max(length, 1)), '\0');
    glGetShaderInfoLog(shader, length, nullptr, log.data());
    glDeleteShader(shader);
    return Error{label + ": shader does not compile: " + log};
  }
  return shader;
}

}  // namespace

ShaderProgram::~ShaderProgram() {
  if (id_ != 0) glDeleteProgram(id_);
}

ShaderProgram::ShaderProgram(ShaderProgram&& other) noexcept
    : id_(std::exchange(other.id_, 0)), locations_(std::move(other.locations_)) {}

ShaderProgram& ShaderProgram::operator=(ShaderProgram&& other) noexcept {
  if (this != &other) {
    if (id_ != 0) glDeleteProgram(id_);
    id_ = std::exchange(other.id_, 0);
    locations_ = std::move(other.locations_);
  }
  return *this;
}

Expected<ShaderProgram> ShaderProgram::from_files(const std::string& vertex_path,
                                                  const std::string& fragment_path) {
  auto vs = read_text(vertex_path);
  if (!vs) return vs.error();
  auto fs = read_text(fragment_path);
  if (!fs) return fs.error();
  return from_source(*vs, *fs, vertex_path + " + " + fragment_path);
}

Expected<ShaderProgram> ShaderProgram::from_source(const std::string& vertex_source,
                                                   const std::string& fragment_source, const std::string& label) {
  auto vs = compile(GL_VERTEX_SHADER, vertex_source, label + " (vertex)");
  if (!vs) return vs.error();
  auto fs = compile(GL_FRAGMENT_SHADER, fragment_source, label + " (fragment)");
  if (!fs) {
    glDeleteShader(*vs);
    return fs.error();
  }
  const GLuint program = glCreateProgram();
  glAttachShader(program, *vs);
  glAttachShader(program, *fs);
  glLinkProgram(program);
  glDeleteShader(*vs);  // flagged for deletion; freed with the program
  glDeleteShader(*fs);
  GLint ok = GL_FALSE;
  glGetProgramiv(program, GL_LINK_STATUS, &ok);
  if (ok != GL_TRUE) {
    GLint length = 0;
    glGetProgramiv(program, GL_INFO_LOG_LENGTH, &length);
    std::string log(static_cast<size_t>(std::max(length, 1)), '\0');
    glGetProgramInfoLog(program, length, nullptr, log.data());
    glDeleteProgram(program);
    return Error{label + ": program does not link: " + log};
  }
  ShaderProgram result;
  result.id_ = program;
  return result;
}

void ShaderProgram::use() const { glUseProgram(id_); }

int ShaderProgram::location(const char* name) {
  auto it = locations_.find(name);
  if (it != locations_.end()) return it->second;
  const int loc = glGetUniformLocation(id_, name);
  locations_.emplace(name, loc);
  return loc;
}

void ShaderProgram::set(const char* name, int value) { glUniform1i(location(name), value); }
void ShaderProgram::set(const char* name, float value) { glUniform1f(location(name), value); }
void ShaderProgram::set(const char* name, const glm::vec2& value) {
  glUniform2fv(location(name), 1, glm::value_ptr(value));
}
void ShaderProgram::set(const char* name, const glm::vec3& value) {
  glUniform3fv(location(name), 1, glm::value_ptr(value));
}
void ShaderProgram::set(const char* name, const glm::vec4& value) {
  glUniform4fv(location(name), 1, glm::value_ptr(value));
}
void ShaderProgram::set(const char* name, const glm::mat3& value) {
  glUniformMatrix3fv(location(name), 1, GL_FALSE, glm::value_ptr(value));
}
void ShaderProgram::set(const char* name, const glm::mat4& value) {
  glUniformMatrix4fv(location(name), 1, GL_FALSE, glm::value_ptr(value));
}

}  // namespace meshreel::render
