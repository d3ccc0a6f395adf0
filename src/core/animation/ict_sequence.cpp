// Synthetic ICT FaceKit performance: linear blendshapes (weights in [0, 1], cubic-smooth between random
// keys) under a slow rigid head motion about the head's centre.
#include "meshreel/ict_sequence.h"

#include <Eigen/Geometry>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <random>

#include <nlohmann/json.hpp>

#include "meshreel/io/atomic_file.h"
#include "meshreel/io/obj.h"
#include "meshreel/units.h"

namespace meshreel {

int IctFaceModel::shape_index(const std::string& name) const {
  for (size_t k = 0; k < shape_names.size(); ++k)
    if (shape_names[k] == name) return int(k);
  return -1;
}

MatrixX3f IctFaceModel::pose(const std::vector<double>& weights) const {
  MatrixX3f P = neutral.V;
  for (size_t k = 0; k < weights.size() && k < deltas.size(); ++k)
    if (weights[k] != 0.0) P += float(weights[k]) * deltas[k];
  return P;
}

Expected<IctFaceModel> load_ict_face_model(const std::string& ict_dir) {
  const std::string obj = ict_dir + "/generic_neutral_mesh.obj";
  const std::string bin = ict_dir + "/ict_expressions_f32.bin";
  const std::string json = ict_dir + "/ict_expressions.json";
  ObjReadParams rp;
  rp.read_material = false;
  auto neutral = read_obj(obj, rp);
  if (!neutral) return neutral.error();
  auto bytes = read_file_bytes(bin);
  if (!bytes) return bytes.error();
  const Eigen::Index V = neutral->V.rows();
  const size_t shape_bytes = size_t(V) * 12;
  if (V == 0 || bytes->size() % shape_bytes != 0) {
    return Error{bin + ": " + std::to_string(bytes->size()) + " bytes is not a whole number of " +
                 std::to_string(V) + "-vertex shapes"};
  }
  const size_t S = bytes->size() / shape_bytes;
  const float mm = float(mm_per_unit(Unit::Centimetre));
  IctFaceModel model;
  model.deltas.resize(S);
  for (size_t s = 0; s < S; ++s) {
    MatrixX3f shape(V, 3);
    std::memcpy(shape.data(), bytes->data() + s * shape_bytes, shape_bytes);
    model.deltas[s] = (shape - neutral->V) * mm;
  }
  model.neutral = std::move(*neutral);
  model.neutral.V *= mm;
  // The names are optional (the compression benchmarks need only the shapes), but when the file is there it
  // must agree with the shapes, or every name-driven take would drive the wrong expression.
  if (std::filesystem::exists(json)) {
    auto text = read_file_bytes(json, size_t(16) << 20);
    if (!text) return text.error();
    const nlohmann::json j = nlohmann::json::parse(*text, nullptr, false);
    if (j.is_discarded() || !j.contains("shape_names") || !j["shape_names"].is_array())
      return Error{json + ": not JSON with a \"shape_names\" array"};
    for (const auto& n : j["shape_names"]) {
      if (!n.is_string()) return Error{json + ": a shape name is not a string"};
      model.shape_names.push_back(n.get<std::string>());
    }
    if (model.shape_names.size() != S)
      return Error{json + ": " + std::to_string(model.shape_names.size()) + " shape names for " +
                   std::to_string(S) + " shapes in " + bin};
  } else {
    for (size_t s = 0; s < S; ++s) model.shape_names.push_back("shape_" + std::to_string(s));
  }
  return model;
}

Mesh ict_face_part(const Mesh& head) {
  Mesh face;
  const Eigen::Index n = std::min<Eigen::Index>(kIctFaceVertices, head.V.rows());
  face.V = head.V.topRows(n);
  std::vector<Eigen::Index> kept;
  for (Eigen::Index f = 0; f < head.F.rows(); ++f)
    if (head.F.row(f).maxCoeff() < n) kept.push_back(f);
  face.F.resize(Eigen::Index(kept.size()), 3);
  for (size_t i = 0; i < kept.size(); ++i) face.F.row(Eigen::Index(i)) = head.F.row(kept[i]);
  // The face keeps its UVs (and the head's material), so its texture still maps.
  if (head.has_uvs()) {
    face.UV = head.UV;
    face.FUV.resize(face.F.rows(), 3);
    for (size_t i = 0; i < kept.size(); ++i) face.FUV.row(Eigen::Index(i)) = head.FUV.row(kept[i]);
  }
  face.material = head.material;
  return face;
}

Expected<Animation> make_ict_sequence(const std::string& ict_dir, const IctSequenceParams& params) {
  if (params.frames <= 0) return Error{"ICT sequence: frame count must be positive"};
  auto model = load_ict_face_model(ict_dir);
  if (!model) return model.error();
  const size_t S = model->deltas.size();
  const std::vector<MatrixX3f>& delta = model->deltas;
  Animation a;
  a.fps = params.fps;
  a.topology = std::move(model->neutral);
  std::mt19937 rng(params.seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const int keys = int(std::ceil(params.frames / params.key_spacing_frames)) + 2;
  std::vector<std::vector<double>> key(S, std::vector<double>(size_t(keys)));
  for (auto& k : key) {
    for (double& x : k) x = u01(rng) < params.active_probability ? u01(rng) : 0.0;
  }
  const double pi = 3.14159265358979323846;
  const double phase[5] = {2 * pi * u01(rng), 2 * pi * u01(rng), 2 * pi * u01(rng), 2 * pi * u01(rng), 2 * pi * u01(rng)};
  const Eigen::RowVector3f centre = bounding_box(a.topology.V).center().transpose();
  a.frames.reserve(size_t(params.frames));
  for (int f = 0; f < params.frames; ++f) {
    const double t = f / params.key_spacing_frames;
    const int k0 = int(std::floor(t));
    const double w = t - k0, s = w * w * (3 - 2 * w);
    MatrixX3f P = a.topology.V;
    for (size_t e = 0; e < S; ++e) {
      const double weight = (1 - s) * key[e][size_t(k0)] + s * key[e][size_t(k0 + 1)];
      if (weight != 0.0) P += float(weight) * delta[e];
    }
    const double tau = f / params.fps;
    const double deg = pi / 180.0 * params.head_rotation_deg;
    const Eigen::Matrix3f R = (Eigen::AngleAxisd(deg * std::sin(0.7 * tau + phase[0]), Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(0.6 * deg * std::sin(0.45 * tau + phase[1]), Eigen::Vector3d::UnitX()))
                                  .toRotationMatrix()
                                  .cast<float>();
    const Eigen::RowVector3f T(float(params.head_translation_mm * std::sin(0.3 * tau + phase[2])),
                               float(0.5 * params.head_translation_mm * std::sin(0.5 * tau + phase[3])),
                               float(0.5 * params.head_translation_mm * std::sin(0.35 * tau + phase[4])));
    MatrixX3f out = ((P.rowwise() - centre) * R.transpose()).rowwise() + (centre + T);
    a.frames.push_back(std::move(out));
  }
  return a;
}

}  // namespace meshreel
