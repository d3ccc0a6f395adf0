#version 330 core
// Modes (see src/render/renderer.cpp): 0 plain material colour, 1 texture, 2 scalar through the colormap
// lookup texture, 3 per-vertex colour, 4 flat colour (wireframe overlay).
in vec3 v_position_view;
in vec3 v_normal_view;
in vec2 v_uv;
in float v_scalar;
in vec3 v_color;

uniform int u_mode;
uniform int u_points;   // 1: round point sprites
uniform int u_lit;      // 0: no normals (a bare point cloud)
uniform int u_derivative_normals;  // 1: face normals from screen-space derivatives (GPU playback)
uniform vec3 u_base_color;
uniform vec4 u_flat_color;
uniform vec2 u_scalar_range;  // (min, max - min)
uniform sampler2D u_texture;
uniform sampler2D u_colormap;

out vec4 frag_color;

vec3 shade(vec3 albedo, vec3 n, vec3 view_dir) {
  // Key light above-left of the camera, a weaker fill from the right, a sky/ground ambient and a soft
  // highlight: enough to read the shape of a face without looking like plastic.
  vec3 key = normalize(vec3(-0.35, 0.45, 0.85));
  vec3 fill = normalize(vec3(0.6, -0.1, 0.8));
  float diffuse = 0.62 * max(dot(n, key), 0.0) + 0.22 * max(dot(n, fill), 0.0);
  vec3 ambient = mix(vec3(0.08, 0.08, 0.09), vec3(0.20, 0.21, 0.24), 0.5 + 0.5 * n.y);
  float spec = 0.10 * pow(max(dot(n, normalize(key + view_dir)), 0.0), 40.0);
  return albedo * (ambient + diffuse) + vec3(spec);
}

void main() {
  if (u_mode == 4) {
    frag_color = u_flat_color;
    return;
  }
  vec3 albedo = u_base_color;
  if (u_mode == 1) {
    // OBJ and MeshReel put v = 0 at the bottom of the image; the texture holds the top row first.
    albedo = texture(u_texture, vec2(v_uv.x, 1.0 - v_uv.y)).rgb;
  } else if (u_mode == 2) {
    float t = clamp((v_scalar - u_scalar_range.x) / u_scalar_range.y, 0.0, 1.0);
    albedo = texture(u_colormap, vec2(t, 0.5)).rgb;
  } else if (u_mode == 3) {
    albedo = v_color;
  }

  vec3 view_dir = normalize(-v_position_view);
  vec3 n;
  if (u_points == 1) {
    vec2 d = gl_PointCoord * 2.0 - 1.0;
    float r2 = dot(d, d);
    if (r2 > 1.0) discard;
    // Without normals each sprite is shaded as a small sphere facing the camera.
    n = u_lit == 1 ? normalize(v_normal_view) : normalize(vec3(d.x, -d.y, sqrt(1.0 - r2)));
  } else if (u_derivative_normals == 1) {
    // GPU playback moves vertices without per-vertex normals: take the face's from the position's slope.
    n = normalize(cross(dFdx(v_position_view), dFdy(v_position_view)));
  } else {
    n = normalize(v_normal_view);
  }
  // Two-sided: scans are open surfaces and their inside shows.
  if (dot(n, view_dir) < 0.0) n = -n;
  frag_color = vec4(shade(albedo, n, view_dir), 1.0);
}
