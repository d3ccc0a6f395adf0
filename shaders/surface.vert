#version 330 core
// One vertex shader for triangles and points; lighting happens in view space (a headlight rig that
// follows the camera, so the side being inspected is always lit).
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec2 a_uv;
layout(location = 3) in float a_scalar;
layout(location = 4) in vec3 a_color;

uniform mat4 u_model_view;
uniform mat4 u_projection;
uniform mat3 u_normal_matrix;
uniform float u_point_size;

out vec3 v_position_view;
out vec3 v_normal_view;
out vec2 v_uv;
out float v_scalar;
out vec3 v_color;

void main() {
  vec4 p = u_model_view * vec4(a_position, 1.0);
  v_position_view = p.xyz;
  v_normal_view = u_normal_matrix * a_normal;
  v_uv = a_uv;
  v_scalar = a_scalar;
  v_color = a_color;
  gl_PointSize = u_point_size;
  gl_Position = u_projection * p;
}
