// glTF 2.0 animation sampling: node TRS channels (LINEAR, STEP, CUBICSPLINE), morph target weights and
// linear blend skinning (glTF 2.0 specification, sections 3.7.2 "Morph Targets", 3.7.3 "Skins" and 3.11
// "Animations"). Vertices come out in the same order as read_gltf's static mesh, which gives the topology.
#include "animation/gltf_animation.h"

#include <Eigen/Geometry>
#include <cmath>

#include "io/gltf_internal.h"
#include "meshreel/io/gltf.h"

namespace meshreel {

namespace {

struct Trs {
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  Eigen::Quaterniond r = Eigen::Quaterniond::Identity();
  Eigen::Vector3d s = Eigen::Vector3d::Ones();
  bool has_matrix = false;
  Eigen::Matrix4d matrix = Eigen::Matrix4d::Identity();
  std::vector<double> weights;

  Eigen::Matrix4d local() const {
    if (has_matrix) return matrix;
    Eigen::Affine3d a = Eigen::Affine3d::Identity();
    a.translate(t);
    a.rotate(r.normalized());
    a.scale(s);
    return a.matrix();
  }
};

struct Channel {
  int node = -1;
  std::string path;  // translation, rotation, scale, weights
  std::vector<float> times;
  std::vector<float> values;
  int width = 0;  // floats per key (per value when cubic: 3 x width per key)
  std::string interpolation = "LINEAR";
};

struct Prim {
  int node = -1;
  std::vector<float> pos;
  std::vector<std::vector<float>> targets;
  std::vector<float> joints, weights;  // 4 per vertex when skinned
  int skin = -1;
};

// Sample value of a channel at time t into `out` (width floats).
void sample(const Channel& c, double t, std::vector<double>& out) {
  out.assign(size_t(c.width), 0.0);
  const size_t n = c.times.size();
  if (n == 0) return;
  const bool cubic = c.interpolation == "CUBICSPLINE";
  const size_t stride = size_t(c.width) * (cubic ? 3 : 1);
  auto value = [&](size_t k, size_t i) { return double(c.values[k * stride + (cubic ? size_t(c.width) : 0) + i]); };
  if (t <= c.times[0] || n == 1) {
    for (int i = 0; i < c.width; ++i) out[size_t(i)] = value(0, size_t(i));
    return;
  }
  if (t >= c.times[n - 1]) {
    for (int i = 0; i < c.width; ++i) out[size_t(i)] = value(n - 1, size_t(i));
    return;
  }
  size_t k = size_t(std::upper_bound(c.times.begin(), c.times.end(), float(t)) - c.times.begin()) - 1;
  k = std::min(k, n - 2);
  const double t0 = c.times[k], t1 = c.times[k + 1], dt = std::max(1e-12, t1 - t0);
  const double u = std::clamp((t - t0) / dt, 0.0, 1.0);
  if (c.interpolation == "STEP") {
    for (int i = 0; i < c.width; ++i) out[size_t(i)] = value(k, size_t(i));
    return;
  }
  if (cubic) {
    const double u2 = u * u, u3 = u2 * u;
    const double h00 = 2 * u3 - 3 * u2 + 1, h10 = u3 - 2 * u2 + u, h01 = -2 * u3 + 3 * u2, h11 = u3 - u2;
    for (size_t i = 0; i < size_t(c.width); ++i) {
      const double p0 = value(k, i), p1 = value(k + 1, i);
      const double m0 = dt * c.values[k * stride + 2 * size_t(c.width) + i];  // out-tangent of k
      const double m1 = dt * c.values[(k + 1) * stride + i];                  // in-tangent of k+1
      out[i] = h00 * p0 + h10 * m0 + h01 * p1 + h11 * m1;
    }
  } else if (c.path == "rotation") {
    Eigen::Quaterniond a(value(k, 3), value(k, 0), value(k, 1), value(k, 2));
    Eigen::Quaterniond b(value(k + 1, 3), value(k + 1, 0), value(k + 1, 1), value(k + 1, 2));
    const Eigen::Quaterniond q = a.normalized().slerp(u, b.normalized());
    out = {q.x(), q.y(), q.z(), q.w()};
    return;
  } else {
    for (size_t i = 0; i < size_t(c.width); ++i) out[i] = (1 - u) * value(k, i) + u * value(k + 1, i);
  }
  if (c.path == "rotation") {
    Eigen::Quaterniond q(out[3], out[0], out[1], out[2]);
    q.normalize();
    out = {q.x(), q.y(), q.z(), q.w()};
  }
}

struct Sampler {
  const tinygltf::Model& model;
  const std::string& path;
  std::vector<Trs> base;
  std::vector<int> parent;
  std::vector<Prim> prims;
  std::vector<Channel> channels;

  Status collect(int node_index, int depth) {
    if (node_index < 0 || size_t(node_index) >= model.nodes.size()) return Error{path + ": node index out of range"};
    if (depth > 64) return Error{path + ": node hierarchy deeper than 64 (cycle?)"};
    const tinygltf::Node& node = model.nodes[size_t(node_index)];
    if (node.mesh >= 0) {
      if (size_t(node.mesh) >= model.meshes.size()) return Error{path + ": node refers to a missing mesh"};
      const tinygltf::Mesh& mesh = model.meshes[size_t(node.mesh)];
      for (const tinygltf::Primitive& p : mesh.primitives) {
        if (p.mode != TINYGLTF_MODE_TRIANGLES && p.mode != -1) continue;
        auto it = p.attributes.find("POSITION");
        if (it == p.attributes.end()) continue;
        Prim prim;
        prim.node = node_index;
        auto pos = gltf::read_floats(model, it->second, 3, path);
        if (!pos) return pos.error();
        prim.pos = std::move(*pos);
        for (const auto& target : p.targets) {
          auto t = target.find("POSITION");
          if (t == target.end()) {
            prim.targets.emplace_back(prim.pos.size(), 0.0f);
            continue;
          }
          auto d = gltf::read_floats(model, t->second, 3, path);
          if (!d) return d.error();
          if (d->size() != prim.pos.size()) return Error{path + ": morph target POSITION count differs from POSITION"};
          prim.targets.push_back(std::move(*d));
        }
        if (node.skin >= 0) {
          if (size_t(node.skin) >= model.skins.size()) return Error{path + ": node refers to a missing skin"};
          auto j = p.attributes.find("JOINTS_0");
          auto w = p.attributes.find("WEIGHTS_0");
          if (j != p.attributes.end() && w != p.attributes.end()) {
            auto jv = gltf::read_floats(model, j->second, 4, path);
            if (!jv) return jv.error();
            auto wv = gltf::read_floats(model, w->second, 4, path);
            if (!wv) return wv.error();
            if (jv->size() / 4 != prim.pos.size() / 3 || wv->size() != jv->size()) {
              return Error{path + ": JOINTS_0/WEIGHTS_0 counts differ from POSITION"};
            }
            const size_t nj = model.skins[size_t(node.skin)].joints.size();
            for (float x : *jv) {
              if (x < 0 || size_t(x) >= nj) return Error{path + ": JOINTS_0 refers to joint " + std::to_string(x) + " of " + std::to_string(nj)};
            }
            prim.joints = std::move(*jv);
            prim.weights = std::move(*wv);
            prim.skin = node.skin;
          }
        }
        prims.push_back(std::move(prim));
      }
    }
    for (int child : node.children) {
      if (child >= 0 && size_t(child) < parent.size()) parent[size_t(child)] = node_index;
      if (Status st = collect(child, depth + 1); !st) return st;
    }
    return Status::Ok();
  }

  void globals(const std::vector<Trs>& trs, std::vector<Eigen::Matrix4d>& G) const {
    const size_t n = trs.size();
    G.assign(n, Eigen::Matrix4d::Identity());
    std::vector<char> done(n, 0);
    std::function<const Eigen::Matrix4d&(size_t, int)> get = [&](size_t i, int depth) -> const Eigen::Matrix4d& {
      if (done[i]) return G[i];
      const int p = parent[i];
      G[i] = (p >= 0 && depth < 64) ? Eigen::Matrix4d(get(size_t(p), depth + 1) * trs[i].local()) : trs[i].local();
      done[i] = 1;
      return G[i];
    };
    for (size_t i = 0; i < n; ++i) get(i, 0);
  }
};

}  // namespace

Expected<LoadedAnimation> sample_gltf_animation(const std::string& path, const AnimationLoadParams& params,
                                                const ProgressFn& progress) {
  auto topo = read_gltf(path);
  if (!topo) return topo.error();
  auto loaded = gltf::load_model(path);
  if (!loaded) return loaded.error();
  const tinygltf::Model& model = *loaded;
  if (model.animations.empty()) return Error{path + ": the file has no animations"};
  if (params.gltf_animation < 0 || size_t(params.gltf_animation) >= model.animations.size()) {
    return Error{path + ": animation " + std::to_string(params.gltf_animation) + " does not exist (the file has " +
                 std::to_string(model.animations.size()) + ")"};
  }
  if (!(params.fps > 0 && params.fps <= 1000)) return Error{path + ": frame rate must be in (0, 1000]"};
  Sampler s{model, path, {}, {}, {}, {}};
  s.base.resize(model.nodes.size());
  s.parent.assign(model.nodes.size(), -1);
  for (size_t i = 0; i < model.nodes.size(); ++i) {
    const tinygltf::Node& n = model.nodes[i];
    Trs& b = s.base[i];
    if (n.matrix.size() == 16) {
      b.has_matrix = true;
      for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r) b.matrix(r, c) = n.matrix[size_t(c * 4 + r)];
    }
    if (n.translation.size() == 3) b.t = Eigen::Vector3d(n.translation[0], n.translation[1], n.translation[2]);
    if (n.rotation.size() == 4) b.r = Eigen::Quaterniond(n.rotation[3], n.rotation[0], n.rotation[1], n.rotation[2]);
    if (n.scale.size() == 3) b.s = Eigen::Vector3d(n.scale[0], n.scale[1], n.scale[2]);
    b.weights = n.weights;
    if (b.weights.empty() && n.mesh >= 0 && size_t(n.mesh) < model.meshes.size()) b.weights = model.meshes[size_t(n.mesh)].weights;
  }
  const int scene = model.defaultScene >= 0 ? model.defaultScene : (model.scenes.empty() ? -1 : 0);
  if (scene < 0 || size_t(scene) >= model.scenes.size()) return Error{path + ": no scene to animate"};
  for (int n : model.scenes[size_t(scene)].nodes) {
    if (Status st = s.collect(n, 0); !st) return st.error();
  }
  // Joints need not be under the scene's mesh nodes: fill parents from every node.
  for (size_t i = 0; i < model.nodes.size(); ++i) {
    for (int c : model.nodes[i].children) {
      if (c >= 0 && size_t(c) < s.parent.size()) s.parent[size_t(c)] = int(i);
    }
  }
  size_t total = 0;
  for (const Prim& p : s.prims) total += p.pos.size() / 3;
  if (total != size_t(topo->V.rows())) {
    return Error{path + ": sampled " + std::to_string(total) + " vertices but the static mesh has " +
                 std::to_string(topo->V.rows())};
  }
  const tinygltf::Animation& anim = model.animations[size_t(params.gltf_animation)];
  double duration = 0.0;
  for (const tinygltf::AnimationChannel& ch : anim.channels) {
    if (ch.sampler < 0 || size_t(ch.sampler) >= anim.samplers.size()) return Error{path + ": channel refers to a missing sampler"};
    if (ch.target_node < 0 || size_t(ch.target_node) >= model.nodes.size()) continue;
    const tinygltf::AnimationSampler& sm = anim.samplers[size_t(ch.sampler)];
    Channel c;
    c.node = ch.target_node;
    c.path = ch.target_path;
    c.interpolation = sm.interpolation.empty() ? "LINEAR" : sm.interpolation;
    auto times = gltf::read_floats(model, sm.input, 1, path);
    if (!times) return times.error();
    c.times = std::move(*times);
    if (c.path == "weights") {
      const int mesh = model.nodes[size_t(c.node)].mesh;
      c.width = mesh >= 0 && size_t(mesh) < model.meshes.size() && !model.meshes[size_t(mesh)].primitives.empty()
                    ? int(model.meshes[size_t(mesh)].primitives[0].targets.size()) : 0;
      if (c.width == 0) continue;
      auto v = gltf::read_floats(model, sm.output, 1, path);
      if (!v) return v.error();
      c.values = std::move(*v);
    } else {
      c.width = c.path == "rotation" ? 4 : 3;
      if (c.path != "rotation" && c.path != "translation" && c.path != "scale") continue;
      auto v = gltf::read_floats(model, sm.output, c.width, path);
      if (!v) return v.error();
      c.values = std::move(*v);
    }
    const size_t per_key = size_t(c.width) * (c.interpolation == "CUBICSPLINE" ? 3 : 1);
    if (c.values.size() != c.times.size() * per_key) {
      return Error{path + ": animation channel on node " + std::to_string(c.node) + " has " +
                   std::to_string(c.values.size()) + " output values for " + std::to_string(c.times.size()) + " keys"};
    }
    if (!c.times.empty()) duration = std::max(duration, double(c.times.back()));
    s.channels.push_back(std::move(c));
  }
  const int64_t frames = int64_t(std::floor(duration * params.fps + 1e-6)) + 1;
  if (frames > params.max_frames) return Error{path + ": " + std::to_string(frames) + " frames at this rate, too many"};

  LoadedAnimation out;
  out.source = AnimationSource::Gltf;
  out.clip_name = anim.name;
  out.animation.fps = params.fps;
  out.animation.topology = std::move(*topo);
  out.animation.frames.reserve(size_t(frames));
  std::vector<double> value;
  std::vector<Eigen::Matrix4d> G;
  for (int64_t f = 0; f < frames; ++f) {
    const double t = double(f) / params.fps;
    std::vector<Trs> trs = s.base;
    for (const Channel& c : s.channels) {
      sample(c, t, value);
      Trs& n = trs[size_t(c.node)];
      if (c.path == "translation") n.t = Eigen::Vector3d(value[0], value[1], value[2]);
      else if (c.path == "scale") n.s = Eigen::Vector3d(value[0], value[1], value[2]);
      else if (c.path == "rotation") n.r = Eigen::Quaterniond(value[3], value[0], value[1], value[2]);
      else if (c.path == "weights") n.weights = value;
      if (c.path != "weights") n.has_matrix = false;
    }
    s.globals(trs, G);
    MatrixX3f V(out.animation.topology.V.rows(), 3);
    Eigen::Index row = 0;
    for (const Prim& p : s.prims) {
      const size_t nv = p.pos.size() / 3;
      const std::vector<double>& w = trs[size_t(p.node)].weights;
      std::vector<Eigen::Matrix4d> joint;
      if (p.skin >= 0) {
        const tinygltf::Skin& skin = model.skins[size_t(p.skin)];
        std::vector<float> ibm;
        if (skin.inverseBindMatrices >= 0) {
          auto m = gltf::read_floats(model, skin.inverseBindMatrices, 16, path);
          if (!m) return m.error();
          ibm = std::move(*m);
        }
        for (size_t j = 0; j < skin.joints.size(); ++j) {
          const int jn = skin.joints[j];
          if (jn < 0 || size_t(jn) >= G.size()) return Error{path + ": skin joint refers to a missing node"};
          Eigen::Matrix4d inv = Eigen::Matrix4d::Identity();
          if (ibm.size() >= 16 * (j + 1)) {
            for (int c = 0; c < 4; ++c)
              for (int r = 0; r < 4; ++r) inv(r, c) = ibm[16 * j + size_t(c * 4 + r)];
          }
          joint.push_back(G[size_t(jn)] * inv);
        }
      }
      for (size_t i = 0; i < nv; ++i) {
        Eigen::Vector3d q(p.pos[3 * i], p.pos[3 * i + 1], p.pos[3 * i + 2]);
        for (size_t k = 0; k < p.targets.size() && k < w.size(); ++k) {
          q += w[k] * Eigen::Vector3d(p.targets[k][3 * i], p.targets[k][3 * i + 1], p.targets[k][3 * i + 2]);
        }
        Eigen::Vector4d h(q.x(), q.y(), q.z(), 1.0);
        Eigen::Vector4d r;
        if (!joint.empty()) {
          Eigen::Matrix4d M = Eigen::Matrix4d::Zero();
          for (int k = 0; k < 4; ++k) M += double(p.weights[4 * i + size_t(k)]) * joint[size_t(p.joints[4 * i + size_t(k)])];
          r = M * h;
        } else {
          r = G[size_t(p.node)] * h;
        }
        V.row(row++) = Eigen::RowVector3f(float(r.x()), float(r.y()), float(r.z()));
      }
    }
    out.animation.frames.push_back(std::move(V));
    if (!report(progress, double(f + 1) / double(frames), "sample glTF animation")) return Error{path + ": cancelled"};
  }
  return out;
}

}  // namespace meshreel
