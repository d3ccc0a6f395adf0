#version 330 core
// One vertex shader for triangles and points; lighting happens in view space (a headlight rig that
// follows the camera, so the side being inspected is always lit).
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec2 a_uv;
layout(location = 3) in float a_scalar;
layout(location = 4) in vec3 a_color;
layout(location = 5) in int a_source_vertex;  // the mesh vertex a (seam-split) GPU vertex comes from

uniform mat4 u_model_view;
uniform mat4 u_projection;
uniform mat3 u_normal_matrix;
uniform float u_point_size;

// GPU playback of a PCA animation (include/meshreel/render/gpu_animation.h): position = mean of the frame +
// sum_k C[k, v] * EVn[3f..3f+2, k]. Coefficients: texel v * n + k; basis: texel f * n + k (xyz).
uniform int u_animated;      // 1: ignore a_position and reconstruct
uniform int u_components;    // n
uniform int u_frame;         // f
uniform vec3 u_mean;         // m[3f..3f+2]
uniform samplerBuffer u_coefficients;
uniform samplerBuffer u_basis;

out vec3 v_position_view;
out vec3 v_normal_view;
out vec2 v_uv;
out float v_scalar;
out vec3 v_color;

void main() {
  vec3 position = a_position;
  if (u_animated == 1) {
    position = u_mean;
    int c0 = a_source_vertex * u_components;
    int b0 = u_frame * u_components;
    for (int k = 0; k < u_components; ++k) {
      position += texelFetch(u_coefficients, c0 + k).r * texelFetch(u_basis, b0 + k).xyz;
    }
  }
  vec4 p = u_model_view * vec4(position, 1.0);
  v_position_view = p.xyz;
  v_normal_view = u_normal_matrix * a_normal;
  v_uv = a_uv;
  v_scalar = a_scalar;
  v_color = a_color;
  gl_PointSize = u_point_size;
  gl_Position = u_projection * p;
}
