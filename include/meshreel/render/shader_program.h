// A linked GLSL program loaded from shaders/ at run time (so shaders can be edited without a rebuild).
// GL names are plain unsigned ints here so that including this header does not pull in GL.
#pragma once

#include <string>
#include <unordered_map>

#include <glm/glm.hpp>

#include "meshreel/status.h"

namespace meshreel::render {

class ShaderProgram {
 public:
  ShaderProgram() = default;
  ~ShaderProgram();
  ShaderProgram(ShaderProgram&& other) noexcept;
  ShaderProgram& operator=(ShaderProgram&& other) noexcept;
  ShaderProgram(const ShaderProgram&) = delete;
  ShaderProgram& operator=(const ShaderProgram&) = delete;

  // Compiles and links; the error names the file and carries the driver's log.
  static Expected<ShaderProgram> from_files(const std::string& vertex_path, const std::string& fragment_path);
  static Expected<ShaderProgram> from_source(const std::string& vertex_source, const std::string& fragment_source,
                                             const std::string& label);

  bool valid() const { return id_ != 0; }
  unsigned id() const { return id_; }
  void use() const;

  // Setting a uniform the driver optimised away is silently ignored: it is not an error in GLSL either.
  void set(const char* name, int value);
  void set(const char* name, float value);
  void set(const char* name, const glm::vec2& value);
  void set(const char* name, const glm::vec3& value);
  void set(const char* name, const glm::vec4& value);
  void set(const char* name, const glm::mat3& value);
  void set(const char* name, const glm::mat4& value);

 private:
  int location(const char* name);

  unsigned id_ = 0;
  std::unordered_map<std::string, int> locations_;
};

}  // namespace meshreel::render
