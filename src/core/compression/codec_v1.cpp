// MeshReel .3ba version 1 (see include/meshreel/codec_v1.h and docs/formats.md).
// Follows L. Vasa, V. Skala, "Connectivity Driven Dynamic Mesh Compression" (CODDYAC, 2007): trajectory
// PCA, then the PCA coefficients ("control trajectories") predicted over the mesh connectivity and
// entropy-coded; the basis coded with prediction in time. Errors are measured as in Z. Karni, C. Gotsman,
// "Compression of soft-body animation sequences" (2004). PCA of animations: M. Alexa, W. Mueller (2000).
// Topology: meshoptimizer's index codec (A. Kapoulkine), then zstd.
#include "meshreel/codec_v1.h"

#include <meshoptimizer.h>
#include <zstd.h>

#include <Eigen/LU>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <map>
#include <numeric>

#include "compression/entropy.h"
#include "meshreel/io/atomic_file.h"
#include "meshreel/legacy_3ba.h"

namespace meshreel {

namespace {

using MatrixXiR = Eigen::Matrix<int32_t, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
constexpr unsigned char kMagic[8] = {0x89, '3', 'B', 'A', '\r', '\n', 0x1a, '\n'};
constexpr uint32_t kVersion = 1;
constexpr int32_t kMaxQuant = 1 << 28;

// Hostile-file limits: far above any capture MeshReel makes, far below what would exhaust memory.
constexpr uint64_t kMaxFrames = 1u << 20, kMaxVertices = 1u << 25, kMaxComponents = 4096;
constexpr uint64_t kMaxTriangles = 1u << 26;

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

uint32_t crc32(const char* data, size_t n) {
  static const auto table = [] {
    std::array<uint32_t, 256> t{};
    for (uint32_t i = 0; i < 256; ++i) {
      uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  uint32_t c = 0xFFFFFFFFu;
  for (size_t i = 0; i < n; ++i) c = table[(c ^ uint8_t(data[i])) & 0xFF] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

template <class T>
void put(std::string& s, T v) {
  s.append(reinterpret_cast<const char*>(&v), sizeof v);
}
template <class T>
T get(const char* p) {
  T v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

// ---- mesh-neighbour prediction order ----

struct Order {
  std::vector<int32_t> order;          // breadth-first over the triangle adjacency
  std::vector<int32_t> start, earlier; // CSR: for order position i, the neighbours coded before it
  std::vector<int32_t> previous;       // vertex coded just before (fallback predictor); -1 for the first
};

Order make_order(const MatrixX3i& F, int64_t V) {
  std::vector<std::vector<int32_t>> adj(static_cast<size_t>(V));
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    for (int c = 0; c < 3; ++c) {
      const int32_t a = F(f, c), b = F(f, (c + 1) % 3);
      adj[size_t(a)].push_back(b);
      adj[size_t(b)].push_back(a);
    }
  }
  for (auto& l : adj) {
    std::sort(l.begin(), l.end());
    l.erase(std::unique(l.begin(), l.end()), l.end());
  }
  Order o;
  std::vector<int32_t> pos(size_t(V), -1);
  o.order.reserve(size_t(V));
  for (int64_t seed = 0; seed < V; ++seed) {
    if (pos[size_t(seed)] >= 0) continue;
    size_t head = o.order.size();
    pos[size_t(seed)] = int32_t(o.order.size());
    o.order.push_back(int32_t(seed));
    while (head < o.order.size()) {
      const int32_t v = o.order[head++];
      for (int32_t u : adj[size_t(v)]) {
        if (pos[size_t(u)] < 0) {
          pos[size_t(u)] = int32_t(o.order.size());
          o.order.push_back(u);
        }
      }
    }
  }
  o.start.resize(size_t(V) + 1);
  o.previous.resize(size_t(V));
  for (int64_t i = 0; i < V; ++i) {
    o.start[size_t(i)] = int32_t(o.earlier.size());
    const int32_t v = o.order[size_t(i)];
    for (int32_t u : adj[size_t(v)]) {
      if (pos[size_t(u)] < i) o.earlier.push_back(u);
    }
    o.previous[size_t(i)] = i > 0 ? o.order[size_t(i - 1)] : -1;
  }
  o.start[size_t(V)] = int32_t(o.earlier.size());
  return o;
}

// Shared by encoder and decoder so both predict identically. `Q` holds quantised values of the vertices
// coded so far, `R` their residuals.
struct Predictor {
  const Order& o;
  void predict(const int32_t* Q, const int32_t* R, int64_t i, int32_t& pred, int& ctx) const {
    const int32_t b = o.start[size_t(i)], e = o.start[size_t(i) + 1];
    if (e > b) {
      int64_t sum = 0, abs_sum = 0;
      for (int32_t j = b; j < e; ++j) {
        const int32_t u = o.earlier[size_t(j)];
        sum += Q[u];
        abs_sum += std::abs(int64_t(R[u]));
      }
      pred = int32_t(std::llround(double(sum) / double(e - b)));
      ctx = entropy::activity_context(abs_sum, e - b);
    } else if (o.previous[size_t(i)] >= 0) {
      const int32_t u = o.previous[size_t(i)];
      pred = Q[u];
      ctx = entropy::activity_context(std::abs(int64_t(R[u])), 1);
    } else {
      pred = 0;
      ctx = 0;
    }
  }
};

std::string encode_coefficients(const MatrixXiR& Q, const Order& o) {
  entropy::RangeEncoder enc;
  const int64_t n = Q.rows(), V = Q.cols();
  std::vector<entropy::IntModel> models(size_t(std::min<int64_t>(std::max<int64_t>(n, 1), 64)));
  std::vector<int32_t> R(static_cast<size_t>(V));
  Predictor p{o};
  for (int64_t k = 0; k < n; ++k) {
    entropy::IntModel& m = models[size_t(std::min<int64_t>(k, int64_t(models.size()) - 1))];
    const int32_t* q = Q.row(k).data();
    for (int64_t i = 0; i < V; ++i) {
      const int32_t v = o.order[size_t(i)];
      int32_t pred;
      int ctx;
      p.predict(q, R.data(), i, pred, ctx);
      R[size_t(v)] = q[v] - pred;
      entropy::encode_int(enc, m, ctx, R[size_t(v)]);
    }
  }
  return enc.finish();
}

bool decode_coefficients(const std::string& bytes, const Order& o, MatrixXiR& Q) {
  entropy::RangeDecoder dec(bytes.data(), bytes.size());
  const int64_t n = Q.rows(), V = Q.cols();
  std::vector<entropy::IntModel> models(size_t(std::min<int64_t>(std::max<int64_t>(n, 1), 64)));
  std::vector<int32_t> R(static_cast<size_t>(V));
  Predictor p{o};
  for (int64_t k = 0; k < n; ++k) {
    entropy::IntModel& m = models[size_t(std::min<int64_t>(k, int64_t(models.size()) - 1))];
    int32_t* q = Q.row(k).data();
    for (int64_t i = 0; i < V; ++i) {
      const int32_t v = o.order[size_t(i)];
      int32_t pred, r;
      int ctx;
      p.predict(q, R.data(), i, pred, ctx);
      if (!entropy::decode_int(dec, m, ctx, r)) return false;
      const int64_t x = int64_t(pred) + r;
      if (x < -kMaxQuant || x > kMaxQuant) return false;
      R[size_t(v)] = r;
      q[v] = int32_t(x);
    }
    if (dec.overrun() > 8) return false;
  }
  return dec.overrun() <= 8;
}

// Basis columns: per column the better of first- and second-order prediction along each coordinate's
// frames.
std::string encode_basis(const MatrixXiR& B) {
  entropy::RangeEncoder enc;
  const int64_t R = B.rows(), n = B.cols(), F = R / 3;
  std::vector<entropy::IntModel> models(16);
  uint16_t order_bit = 1024;
  for (int64_t k = 0; k < n; ++k) {
    int64_t cost[2] = {0, 0};
    for (int c = 0; c < 3; ++c)
      for (int64_t f = 2; f < F; ++f) {
        const int64_t x = B(3 * f + c, k), a = B(3 * (f - 1) + c, k), b = B(3 * (f - 2) + c, k);
        cost[0] += std::abs(x - a);
        cost[1] += std::abs(x - 2 * a + b);
      }
    const int second = cost[1] < cost[0];
    enc.encode(order_bit, second);
    entropy::IntModel& m = models[size_t(std::min<int64_t>(k / 4, 15))];
    for (int c = 0; c < 3; ++c) {
      int32_t prev_r = 0;
      for (int64_t f = 0; f < F; ++f) {
        int64_t pred = 0;
        if (f >= 2 && second) pred = 2 * int64_t(B(3 * (f - 1) + c, k)) - B(3 * (f - 2) + c, k);
        else if (f >= 1) pred = B(3 * (f - 1) + c, k);
        const int32_t r = int32_t(B(3 * f + c, k) - pred);
        entropy::encode_int(enc, m, entropy::activity_context(std::abs(int64_t(prev_r)), 1), r);
        prev_r = r;
      }
    }
  }
  return enc.finish();
}

bool decode_basis(const std::string& bytes, MatrixXiR& B) {
  entropy::RangeDecoder dec(bytes.data(), bytes.size());
  const int64_t R = B.rows(), n = B.cols(), F = R / 3;
  std::vector<entropy::IntModel> models(16);
  uint16_t order_bit = 1024;
  for (int64_t k = 0; k < n; ++k) {
    const int second = dec.decode(order_bit);
    entropy::IntModel& m = models[size_t(std::min<int64_t>(k / 4, 15))];
    for (int c = 0; c < 3; ++c) {
      int32_t prev_r = 0;
      for (int64_t f = 0; f < F; ++f) {
        int64_t pred = 0;
        if (f >= 2 && second) pred = 2 * int64_t(B(3 * (f - 1) + c, k)) - B(3 * (f - 2) + c, k);
        else if (f >= 1) pred = B(3 * (f - 1) + c, k);
        int32_t r;
        if (!entropy::decode_int(dec, m, entropy::activity_context(std::abs(int64_t(prev_r)), 1), r)) return false;
        const int64_t x = pred + r;
        if (x < -kMaxQuant || x > kMaxQuant) return false;
        B(3 * f + c, k) = int32_t(x);
        prev_r = r;
      }
    }
    if (dec.overrun() > 8) return false;
  }
  return dec.overrun() <= 8;
}

// ---- The head track ----
//
// Per frame the pose as a unit quaternion (sign-aligned to the previous frame's, so it moves continuously
// even near 180 degrees) and a translation, quantised (kHeadQuatStep: under 2e-5 rad, 3 um at 150 mm from
// the axis; kHeadMmStep: 0.5 um) and predicted from the two frames before (a head moves smoothly), residuals
// range-coded: ~10 bytes a frame instead of 96 raw.
constexpr double kHeadQuatStep = 1e-5, kHeadMmStep = 1e-3;

std::string encode_head_track(const std::vector<Eigen::Matrix4d>& poses) {
  std::string out;
  put(out, kHeadQuatStep);
  put(out, kHeadMmStep);
  entropy::RangeEncoder enc;
  std::vector<entropy::IntModel> models(7);
  std::array<int64_t, 7> p1{}, p2{};
  std::array<int32_t, 7> prev_r{};
  Eigen::Quaterniond last = Eigen::Quaterniond::Identity();
  for (size_t f = 0; f < poses.size(); ++f) {
    Eigen::Quaterniond q(Eigen::Matrix3d(poses[f].topLeftCorner<3, 3>()));
    q.normalize();
    if (f > 0 && q.coeffs().dot(last.coeffs()) < 0) q.coeffs() = -q.coeffs();
    last = q;
    const Eigen::Vector3d t = poses[f].topRightCorner<3, 1>();
    const double v[7] = {q.w(), q.x(), q.y(), q.z(), t.x(), t.y(), t.z()};
    for (int c = 0; c < 7; ++c) {
      const double step = c < 4 ? kHeadQuatStep : kHeadMmStep;
      const int64_t x = std::clamp<int64_t>(std::llround(v[c] / step), -kMaxQuant, kMaxQuant);
      const int64_t pred = f >= 2 ? 2 * p1[size_t(c)] - p2[size_t(c)] : f == 1 ? p1[size_t(c)] : 0;
      const int32_t r = int32_t(std::clamp<int64_t>(x - pred, -(int64_t(1) << 29), (int64_t(1) << 29)));
      entropy::encode_int(enc, models[size_t(c)], entropy::activity_context(std::abs(int64_t(prev_r[size_t(c)])), 1), r);
      prev_r[size_t(c)] = r;
      p2[size_t(c)] = p1[size_t(c)];
      p1[size_t(c)] = pred + r;
    }
  }
  return out + enc.finish();
}

// Empty string on success, else what is wrong.
std::string decode_head_track(const std::string& bytes, uint64_t F, std::vector<Eigen::Matrix4d>& poses) {
  if (bytes.size() < 16) return "head track is truncated";
  const double qstep = get<double>(bytes.data()), tstep = get<double>(bytes.data() + 8);
  if (!(qstep > 0 && qstep < 0.1 && tstep > 0 && tstep < 100)) return "head track has bad quantisation steps";
  entropy::RangeDecoder dec(bytes.data() + 16, bytes.size() - 16);
  std::vector<entropy::IntModel> models(7);
  std::array<int64_t, 7> p1{}, p2{};
  std::array<int32_t, 7> prev_r{};
  for (uint64_t f = 0; f < F; ++f) {
    double v[7];
    for (int c = 0; c < 7; ++c) {
      const int64_t pred = f >= 2 ? 2 * p1[size_t(c)] - p2[size_t(c)] : f == 1 ? p1[size_t(c)] : 0;
      int32_t r;
      if (!entropy::decode_int(dec, models[size_t(c)], entropy::activity_context(std::abs(int64_t(prev_r[size_t(c)])), 1), r))
        return "head track stream is corrupt";
      const int64_t x = pred + r;
      if (x < -kMaxQuant || x > kMaxQuant) return "head track value out of range at frame " + std::to_string(f);
      prev_r[size_t(c)] = r;
      p2[size_t(c)] = p1[size_t(c)];
      p1[size_t(c)] = x;
      v[c] = double(x) * (c < 4 ? qstep : tstep);
    }
    if (dec.overrun() > 8) return "head track stream is truncated";
    Eigen::Quaterniond q(v[0], v[1], v[2], v[3]);
    const double norm = q.norm();
    if (!(norm > 0.5 && norm < 1.5)) return "head pose of frame " + std::to_string(f) + " is not a rotation";
    q.normalize();
    Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
    T.topLeftCorner<3, 3>() = q.toRotationMatrix();
    T.topRightCorner<3, 1>() = Eigen::Vector3d(v[4], v[5], v[6]);
    poses.push_back(T);
  }
  return {};
}

// ---- zstd and meshoptimizer helpers ----

std::string zstd(const std::string& raw, int level) {
  std::string out(ZSTD_compressBound(raw.size()), '\0');
  const size_t n = ZSTD_compress(out.data(), out.size(), raw.data(), raw.size(), level);
  out.resize(ZSTD_isError(n) ? 0 : n);
  return out;
}

std::string encode_indices(const MatrixX3i& F, int64_t vertex_count) {
  std::vector<unsigned int> idx(size_t(F.size()));
  for (Eigen::Index i = 0; i < F.size(); ++i) idx[size_t(i)] = unsigned(F.data()[i]);
  std::string buf(meshopt_encodeIndexBufferBound(idx.size(), size_t(std::max<int64_t>(vertex_count, 1))), '\0');
  buf.resize(meshopt_encodeIndexBuffer(reinterpret_cast<unsigned char*>(buf.data()), buf.size(), idx.data(), idx.size()));
  return buf;
}


// Texture coordinates conditioned on the (decoded) triangles: per corner, "the vertex's first UV" (most
// corners), "a UV not seen before" (its index relative to the next new one and its value predicted from
// the triangle's earlier corners), or "another known UV" (index relative to the previous corner's).
// UVs that no corner uses follow at the end, delta-coded.
struct UvStreamModels {
  uint16_t is_first[2] = {1024, 1024};
  uint16_t is_new[2] = {1024, 1024};
  entropy::IntModel index, value_u, value_v, other;
};

std::string encode_uvs(const MatrixX3i& Fd, const MatrixX3i& FUVr, const std::vector<std::array<int32_t, 2>>& q, int64_t V) {
  entropy::RangeEncoder enc;
  UvStreamModels m;
  const int64_t U = int64_t(q.size());
  std::vector<int32_t> first_uv(static_cast<size_t>(V), -1);
  std::vector<char> known(static_cast<size_t>(U), 0);
  int64_t next_new = 0;
  std::array<int32_t, 2> last_value = {0, 0};
  for (Eigen::Index t = 0; t < Fd.rows(); ++t) {
    for (int c = 0; c < 3; ++c) {
      const int32_t v = Fd(t, c), uv = FUVr(t, c);
      const int seen = first_uv[size_t(v)] >= 0;
      const int first = seen && uv == first_uv[size_t(v)];
      enc.encode(m.is_first[seen], first);
      if (!first) {
        const int is_new = !known[size_t(uv)];
        enc.encode(m.is_new[seen], is_new);
        if (is_new) {
          entropy::encode_int(enc, m.index, 0, int32_t(uv - next_new));
          std::array<int64_t, 2> pred = {last_value[0], last_value[1]};
          if (c > 0) {
            pred = {0, 0};
            for (int k = 0; k < c; ++k) {
              pred[0] += q[size_t(FUVr(t, k))][0];
              pred[1] += q[size_t(FUVr(t, k))][1];
            }
            pred[0] = (pred[0] + c / 2) / c;
            pred[1] = (pred[1] + c / 2) / c;
          }
          entropy::encode_int(enc, m.value_u, 0, int32_t(q[size_t(uv)][0] - pred[0]));
          entropy::encode_int(enc, m.value_v, 0, int32_t(q[size_t(uv)][1] - pred[1]));
          known[size_t(uv)] = 1;
          last_value = q[size_t(uv)];
          next_new = std::max<int64_t>(next_new, uv + 1);
        } else {
          const int32_t prev = c > 0 ? FUVr(t, c - 1) : (t > 0 ? FUVr(t - 1, 2) : 0);
          entropy::encode_int(enc, m.other, 0, int32_t(uv - prev));
        }
      }
      if (!seen) first_uv[size_t(v)] = uv;
    }
  }
  for (int64_t i = 0; i < U; ++i) {
    if (known[size_t(i)]) continue;
    entropy::encode_int(enc, m.value_u, 1, int32_t(q[size_t(i)][0] - last_value[0]));
    entropy::encode_int(enc, m.value_v, 1, int32_t(q[size_t(i)][1] - last_value[1]));
    last_value = q[size_t(i)];
  }
  return enc.finish();
}

bool decode_uvs(const std::string& bytes, const MatrixX3i& Fd, int64_t V, int64_t U, int uv_bits, MatrixX3i& FUV,
                std::vector<std::array<int32_t, 2>>& q) {
  entropy::RangeDecoder dec(bytes.data(), bytes.size());
  UvStreamModels m;
  const int32_t levels = int32_t((1u << uv_bits) - 1);
  q.assign(size_t(U), {0, 0});
  FUV.resize(Fd.rows(), 3);
  std::vector<int32_t> first_uv(static_cast<size_t>(V), -1);
  std::vector<char> known(static_cast<size_t>(U), 0);
  int64_t next_new = 0;
  std::array<int32_t, 2> last_value = {0, 0};
  auto value_ok = [&](int64_t x) { return x >= 0 && x <= levels; };
  for (Eigen::Index t = 0; t < Fd.rows(); ++t) {
    for (int c = 0; c < 3; ++c) {
      const int32_t v = Fd(t, c);
      const int seen = first_uv[size_t(v)] >= 0;
      int32_t uv;
      if (seen && dec.decode(m.is_first[seen])) {
        uv = first_uv[size_t(v)];
      } else {
        if (!seen && dec.decode(m.is_first[seen])) return false;  // "first" is impossible for an unseen vertex
        int32_t r;
        if (dec.decode(m.is_new[seen])) {
          if (!entropy::decode_int(dec, m.index, 0, r)) return false;
          const int64_t idx = next_new + r;
          if (idx < 0 || idx >= U || known[size_t(idx)]) return false;
          uv = int32_t(idx);
          std::array<int64_t, 2> pred = {last_value[0], last_value[1]};
          if (c > 0) {
            pred = {0, 0};
            for (int k = 0; k < c; ++k) {
              pred[0] += q[size_t(FUV(t, k))][0];
              pred[1] += q[size_t(FUV(t, k))][1];
            }
            pred[0] = (pred[0] + c / 2) / c;
            pred[1] = (pred[1] + c / 2) / c;
          }
          int32_t du, dv;
          if (!entropy::decode_int(dec, m.value_u, 0, du) || !entropy::decode_int(dec, m.value_v, 0, dv)) return false;
          if (!value_ok(pred[0] + du) || !value_ok(pred[1] + dv)) return false;
          q[size_t(uv)] = {int32_t(pred[0] + du), int32_t(pred[1] + dv)};
          known[size_t(uv)] = 1;
          last_value = q[size_t(uv)];
          next_new = std::max<int64_t>(next_new, idx + 1);
        } else {
          if (!entropy::decode_int(dec, m.other, 0, r)) return false;
          const int32_t prev = c > 0 ? FUV(t, c - 1) : (t > 0 ? FUV(t - 1, 2) : 0);
          const int64_t idx = int64_t(prev) + r;
          if (idx < 0 || idx >= U || !known[size_t(idx)]) return false;
          uv = int32_t(idx);
        }
      }
      FUV(t, c) = uv;
      if (!seen) first_uv[size_t(v)] = uv;
    }
    if (dec.overrun() > 8) return false;
  }
  for (int64_t i = 0; i < U; ++i) {
    if (known[size_t(i)]) continue;
    int32_t du, dv;
    if (!entropy::decode_int(dec, m.value_u, 1, du) || !entropy::decode_int(dec, m.value_v, 1, dv)) return false;
    if (!value_ok(int64_t(last_value[0]) + du) || !value_ok(int64_t(last_value[1]) + dv)) return false;
    q[size_t(i)] = {last_value[0] + du, last_value[1] + dv};
    last_value = q[size_t(i)];
    if (dec.overrun() > 8) return false;
  }
  return dec.overrun() <= 8;
}

// meshoptimizer's index codec may rotate a triangle's corners (keeping its winding): returns the decoded
// triangles and applies the same rotation to per-corner data.
MatrixX3i decoded_rotation(const std::string& encoded, const MatrixX3i& F, MatrixX3i* per_corner) {
  std::vector<unsigned int> idx(size_t(F.size()));
  MatrixX3i Fd = F;
  if (F.rows() == 0 ||
      meshopt_decodeIndexBuffer(idx.data(), idx.size(), 4, reinterpret_cast<const unsigned char*>(encoded.data()), encoded.size()) != 0) {
    return Fd;
  }
  for (Eigen::Index t = 0; t < F.rows(); ++t) {
    int rot = 0;
    for (int r = 0; r < 3; ++r) {
      if (int32_t(idx[size_t(3 * t)]) == F(t, r) && int32_t(idx[size_t(3 * t + 1)]) == F(t, (r + 1) % 3) &&
          int32_t(idx[size_t(3 * t + 2)]) == F(t, (r + 2) % 3)) {
        rot = r;
        break;
      }
    }
    for (int c = 0; c < 3; ++c) {
      Fd(t, c) = F(t, (c + rot) % 3);
    }
    if (per_corner) {
      const Eigen::RowVector3i row = per_corner->row(t);
      for (int c = 0; c < 3; ++c) (*per_corner)(t, c) = row((c + rot) % 3);
    }
  }
  return Fd;
}

struct Header {
  uint32_t frames = 0, vertices = 0, components = 0, triangles = 0, uvs = 0;
  double fps = 30.0;
  uint8_t unit = 0;  // 0 mm (the only unit written today; the field exists for readers to check)
  uint8_t uv_bits = 0;
  uint8_t has_texture = 0;
  uint8_t reserved = 0;
  float coefficient_step_mm = 0.0f;
  static constexpr size_t kBytes = 4 * 5 + 8 + 4 + 4;
  std::string bytes() const {
    std::string s;
    put(s, frames);
    put(s, vertices);
    put(s, components);
    put(s, triangles);
    put(s, uvs);
    put(s, fps);
    put(s, unit);
    put(s, uv_bits);
    put(s, has_texture);
    put(s, reserved);
    put(s, coefficient_step_mm);
    return s;
  }
  static Header parse(const char* p) {
    Header h;
    h.frames = get<uint32_t>(p);
    h.vertices = get<uint32_t>(p + 4);
    h.components = get<uint32_t>(p + 8);
    h.triangles = get<uint32_t>(p + 12);
    h.uvs = get<uint32_t>(p + 16);
    h.fps = get<double>(p + 20);
    h.unit = uint8_t(p[28]);
    h.uv_bits = uint8_t(p[29]);
    h.has_texture = uint8_t(p[30]);
    h.reserved = uint8_t(p[31]);
    h.coefficient_step_mm = get<float>(p + 32);
    return h;
  }
};

void add_section(std::string& out, const char* tag, const std::string& raw, bool compress, int level,
                 uint64_t* stored_size = nullptr) {
  const std::string stored = compress ? zstd(raw, level) : raw;
  out.append(tag, 4);
  put(out, uint32_t(compress ? 1 : 0));
  put(out, uint64_t(raw.size()));
  put(out, uint64_t(stored.size()));
  put(out, crc32(stored.data(), stored.size()));
  out += stored;
  if (stored_size) *stored_size += 4 + 4 + 8 + 8 + 4 + stored.size();
}

// ---- quantisation ----

struct Quantised {
  int n = 0;
  double step = 0;               // coefficient step, mm
  std::vector<float> basis_step; // per column
  MatrixXiR B;                   // 3F x n
  MatrixXiR C;                   // n x V
};

MatrixXfR dequantise_basis(const MatrixXiR& B, const std::vector<float>& step) {
  MatrixXfR EV(B.rows(), B.cols());
  for (Eigen::Index k = 0; k < B.cols(); ++k) EV.col(k) = B.col(k).cast<float>() * step[size_t(k)];
  return EV;
}

// Largest vertex error (or the KG error) of EVq * (step * C) + m against D. With `stop_above`, returns as soon
// as the error is known to exceed it (a value above it, not the error): a failing trial of the step search
// then costs a block or two, because the blocks worst in the previous call go first.
struct Measure {
  const MatrixXfR& D;
  const VectorXf& m;
  bool kg = false;
  double ref = 1.0;  // ||S||^2 for KG
  mutable std::vector<double> last;  // per 32-frame block, from the previous call
  double operator()(const MatrixXfR& EVq, const MatrixXfR& Cq,
                    double stop_above = std::numeric_limits<double>::infinity()) const {
    // 32 frames per product: a 96-row GEMM runs near peak where a 3-row one does not.
    const Eigen::Index F = D.rows() / 3, V = D.cols(), n = EVq.cols(), blocks = (F + 31) / 32;
    std::vector<Eigen::Index> order(static_cast<size_t>(blocks));
    std::iota(order.begin(), order.end(), 0);
    if (last.size() == size_t(blocks)) {
      std::stable_sort(order.begin(), order.end(), [&](Eigen::Index a, Eigen::Index b) { return last[size_t(a)] > last[size_t(b)]; });
    } else {
      last.assign(size_t(blocks), 0.0);
    }
    auto value = [&](double worst, double sum) { return kg ? 100.0 * std::sqrt(sum / std::max(ref, 1e-300)) : std::sqrt(worst); };
    double worst = 0.0, sum = 0.0;
    MatrixXfR block;
    for (const Eigen::Index b : order) {
      const Eigen::Index f0 = 32 * b, nf = std::min<Eigen::Index>(32, F - f0);
      if (n > 0) block.noalias() = EVq.middleRows(3 * f0, 3 * nf) * Cq;
      else block.setZero(3 * nf, V);
      block -= D.middleRows(3 * f0, 3 * nf);
      block.colwise() += m.segment(3 * f0, 3 * nf);
      if (kg) {
        last[size_t(b)] = block.cast<double>().squaredNorm();
        sum += last[size_t(b)];
      } else {
        double e = 0.0;
        for (Eigen::Index f = 0; f < nf; ++f) {
          e = std::max(e, double((block.row(3 * f).array().square() + block.row(3 * f + 1).array().square() +
                                  block.row(3 * f + 2).array().square()).maxCoeff()));
        }
        last[size_t(b)] = e;
        worst = std::max(worst, e);
      }
      if (value(worst, sum) > stop_above) break;
    }
    return value(worst, sum);
  }
};
}  // namespace

bool is_v1(const std::string& bytes) { return bytes.size() >= 8 && std::memcmp(bytes.data(), kMagic, 8) == 0; }

Expected<CodecV1Result> encode_v1(const Animation& a, const CodecV1Params& params, const ProgressFn& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  if (!a.head_poses.empty() && a.head_poses.size() != a.frames.size())
    return Error{"v1 codec: the head track has " + std::to_string(a.head_poses.size()) + " poses for " +
                 std::to_string(a.frames.size()) + " frames"};
  if (params.components < 0 || params.max_error_mm < 0 || params.kg_percent < 0 || params.coefficient_step_mm < 0) {
    return Error{"v1 codec: counts, bounds and steps must not be negative"};
  }
  if (params.components == 0 && params.max_error_mm == 0 && params.kg_percent == 0) {
    return Error{"v1 codec: give a component count, a maximum error in mm or a KG error in percent"};
  }
  if (params.uv_bits < 8 || params.uv_bits > 16) return Error{"v1 codec: uv_bits must be 8..16"};
  if (a.frames.empty()) return Error{"v1 codec: the animation has no frames"};
  const Eigen::Index V = a.frames[0].rows();
  for (size_t f = 0; f < a.frames.size(); ++f) {
    if (a.frames[f].rows() != V) return Error{"v1 codec: frame " + std::to_string(f) + " has a different vertex count"};
  }
  if (uint64_t(a.frames.size()) > kMaxFrames || uint64_t(V) > kMaxVertices || uint64_t(a.topology.F.rows()) > kMaxTriangles) {
    return Error{"v1 codec: animation larger than the format's limits"};
  }
  const MatrixXfR D = trajectory_matrix(a);
  const Eigen::Index R = D.rows();
  // Truncation gets part of the error budget, quantisation the rest.
  const bool use_kg = params.max_error_mm == 0 && params.kg_percent > 0;
  const double target = use_kg ? params.kg_percent : params.max_error_mm;
  PcaParams pp;
  pp.components = params.components;
  if (params.components == 0) {
    if (use_kg) pp.kg_percent = 0.5 * target;
    else pp.max_error_mm = 0.45 * target;
  }
  auto pca = pca_compress_matrix(D, pp, [&](double f, std::string_view s) { return report(progress, 0.4 * f, s); });
  if (!pca) return pca.error();
  const VectorXf& m = pca->pca.mean;
  MatrixXfR S = D;
  S.colwise() -= m;
  const double ref = S.cast<double>().squaredNorm();
  const MatrixXfR& EV = pca->pca.basis;
  const MatrixXfR& Cfull = pca->pca.coeffs;
  Measure measure{D, m, use_kg, ref, {}};
  const int nmax = int(EV.cols());

  // Candidate component counts: with a bound, the smallest n meeting shares of it by truncation alone.
  std::vector<int> candidates;
  if (params.components > 0) {
    candidates.push_back(nmax);
  } else {
    candidates.push_back(nmax);  // the PCA already met 0.45 of the bound by truncation alone
    for (double share : {0.65, 0.8}) {
      int hi = nmax;  // truncation at hi meets share*target (nmax does by construction)
      if (!use_kg) {
        const int64_t k = components_for_max_error(D, pca->pca, share * target);
        if (k >= 0) hi = int(k);
      } else {
        int lo = -1;
        while (hi - lo > 1) {
          const int mid = (lo + hi) / 2;
          if (measure(EV.leftCols(mid), Cfull.topRows(mid)) <= share * target) hi = mid;
          else lo = mid;
        }
      }
      if (candidates.empty() || candidates.back() != hi) candidates.push_back(hi);
    }
  }
  if (!report(progress, 0.5, "quantise")) return Error{"v1 codec: cancelled"};

  const Order order = make_order(a.topology.F, V);
  Quantised best;
  double error_per_step = 0.0;  // quantisation error per unit step seen on the previous candidate
  uint64_t best_bytes = UINT64_MAX;
  std::string best_coef, best_basis;
  CodecV1Result result;
  for (size_t ci = 0; ci < candidates.size(); ++ci) {
    const int n = candidates[ci];
    const double trunc = measure(EV.leftCols(n), Cfull.topRows(n));
    double goal = params.components > 0 ? std::max(1.1 * trunc, 1e-6) : target;
    // First guess for the step: the quantisation error of one step is about 1 x step for max error.
    double q = params.coefficient_step_mm > 0 ? params.coefficient_step_mm : std::max(goal - trunc, 0.05 * goal);
    if (params.coefficient_step_mm == 0 && !use_kg && error_per_step > 0) q = std::max(goal - trunc, 0.05 * goal) / error_per_step;
    if (use_kg && params.coefficient_step_mm == 0) q = std::max(1e-6, 0.02 * std::sqrt(ref / double(R * V)) * std::max(goal - trunc, 0.05 * goal));
    // Basis steps from that guess: each column's error at most ~a tenth of the coefficient error.
    Quantised qz;
    qz.n = n;
    qz.basis_step.resize(size_t(n));
    qz.B.resize(R, n);
    for (int k = 0; k < n; ++k) {
      const double cmax = std::max(1e-12, double(Cfull.row(k).cwiseAbs().maxCoeff()));
      double step = 0.35 * q / (std::sqrt(double(std::max(n, 1))) * cmax);
      const double emax = std::max(1e-30, double(EV.col(k).cwiseAbs().maxCoeff()));
      step = std::clamp(step, emax / double(kMaxQuant / 2), std::max(emax, 1e-30) / 4.0);
      qz.basis_step[size_t(k)] = float(step);
      for (Eigen::Index r = 0; r < R; ++r) qz.B(r, k) = int32_t(std::lround(EV(r, k) / step));
    }
    const MatrixXfR EVq = dequantise_basis(qz.B, qz.basis_step);
    // Re-fit the coefficients to the quantised basis (least squares; the basis is nearly orthonormal).
    MatrixXfR Cfit;
    if (n > 0) {
      const Eigen::MatrixXd G = (EVq.transpose() * EVq).cast<double>();
      const Eigen::MatrixXd rhs = (EVq.transpose() * S).cast<double>();
      Cfit = G.ldlt().solve(rhs).cast<float>();
    } else {
      Cfit.resize(0, V);
    }
    const double cabs = n > 0 ? double(Cfit.cwiseAbs().maxCoeff()) : 0.0;
    auto quantise = [&](double step) {
      step = std::max(step, cabs / double(kMaxQuant / 2));
      MatrixXiR Ci(n, V);
      for (Eigen::Index i = 0; i < Ci.size(); ++i) Ci.data()[i] = int32_t(std::lround(Cfit.data()[i] / step));
      return std::make_pair(Ci, step);
    };
    auto error_of = [&](const MatrixXiR& Ci, double step, double stop_above) {
      return measure(EVq, MatrixXfR(Ci.cast<float>() * float(step)), stop_above);
    };
    double lo = 0, hi = 0, chosen = q;
    if (params.coefficient_step_mm == 0) {
      // Bracket then bisect the step on a log scale; the error grows monotonically with it in practice.
      bool found = false;
      for (int it = 0; it < 14; ++it) {
        auto [Ci, step] = quantise(q);
        const double e = error_of(Ci, step, goal);
        ++result.trials;
        // Only a trial that met the goal measured every frame (a failing one stops early).
        if (!use_kg && e > trunc && e <= goal) error_per_step = (e - trunc) / step;
        if (e <= goal) {
          lo = q;
          chosen = q;
          found = true;
        } else {
          hi = q;
        }
        if (found && hi > 0 && hi / lo < 1.1) break;
        if (hi == 0) q *= 1.7;
        else if (lo == 0) q /= 2.0;
        else q = std::sqrt(lo * hi);
      }
      if (!found) {
        chosen = q;
        result.bound_met = false;
      }
      if (!report(progress, 0.5 + 0.4 * double(ci + 1) / double(candidates.size()), "search quantisation")) {
        return Error{"v1 codec: cancelled"};
      }
    }
    auto [Ci, step] = quantise(chosen);
    qz.step = step;
    qz.C = std::move(Ci);
    std::string coef = encode_coefficients(qz.C, order);
    std::string basis = encode_basis(qz.B);
    const uint64_t bytes = coef.size() + basis.size() + 4 * size_t(n);
    if (bytes < best_bytes) {
      best_bytes = bytes;
      best = std::move(qz);
      best_coef = std::move(coef);
      best_basis = std::move(basis);
    }
  }
  if (!report(progress, 0.92, "write")) return Error{"v1 codec: cancelled"};

  // ---- container ----
  const Mesh& t = a.topology;
  const bool uv = t.has_uvs();
  std::string texture;
  if (params.embed_texture) {
    if (!t.material.texture_data.empty()) {
      texture.assign(t.material.texture_data.begin(), t.material.texture_data.end());
    } else if (!t.material.texture_path.empty()) {
      auto bytes = read_file_bytes(t.material.texture_path, size_t(256) << 20);
      if (bytes) texture = std::move(*bytes);
    }
  }
  Header h;
  h.frames = uint32_t(a.frames.size());
  h.vertices = uint32_t(V);
  h.components = uint32_t(best.n);
  h.triangles = uint32_t(t.F.rows());
  h.uvs = uv ? uint32_t(t.UV.rows()) : 0;
  h.fps = a.fps;
  h.uv_bits = uint8_t(uv ? params.uv_bits : 0);
  h.has_texture = texture.empty() ? 0 : 1;
  h.coefficient_step_mm = float(best.step);
  best.step = h.coefficient_step_mm;  // the decoder sees the float
  CodecV1Sizes& sz = result.sizes;
  std::string out(reinterpret_cast<const char*>(kMagic), 8);
  put(out, kVersion);
  sz.header = out.size();
  add_section(out, "HEAD", h.bytes(), false, 0, &sz.header);
  std::string mean(reinterpret_cast<const char*>(m.data()), size_t(m.size()) * 4);
  add_section(out, "MEAN", mean, true, params.zstd_level, &sz.mean);
  std::string bstep(reinterpret_cast<const char*>(best.basis_step.data()), best.basis_step.size() * 4);
  add_section(out, "BSTP", bstep, false, 0, &sz.basis);
  add_section(out, "BASI", best_basis, false, 0, &sz.basis);
  add_section(out, "COEF", best_coef, false, 0, &sz.coefficients);
  const std::string tris = encode_indices(t.F, V);
  add_section(out, "TRIS", tris, true, params.zstd_level, &sz.topology);
  if (uv) {
    MatrixX3i FUVr = t.FUV;
    const MatrixX3i Fd = decoded_rotation(tris, t.F, &FUVr);
    const float umin = t.UV.col(0).minCoeff(), umax = t.UV.col(0).maxCoeff();
    const float vmin = t.UV.col(1).minCoeff(), vmax = t.UV.col(1).maxCoeff();
    const double levels = double((1u << params.uv_bits) - 1);
    std::vector<std::array<int32_t, 2>> qv(size_t(t.UV.rows()));
    for (Eigen::Index i = 0; i < t.UV.rows(); ++i) {
      qv[size_t(i)][0] = int32_t(std::lround(umax > umin ? (t.UV(i, 0) - umin) / (umax - umin) * levels : 0.0));
      qv[size_t(i)][1] = int32_t(std::lround(vmax > vmin ? (t.UV(i, 1) - vmin) / (vmax - vmin) * levels : 0.0));
    }
    std::string uvs;
    put(uvs, umin);
    put(uvs, umax);
    put(uvs, vmin);
    put(uvs, vmax);
    uvs += encode_uvs(Fd, FUVr, qv, V);
    add_section(out, "UVS ", uvs, false, 0, &sz.uvs);
  }
  if (!texture.empty()) add_section(out, "TEXR", texture, false, 0, &sz.texture);
  if (!a.head_poses.empty()) add_section(out, "HPQ1", encode_head_track(a.head_poses), false, 0, &sz.header);
  add_section(out, "END ", std::string(), false, 0, &sz.header);
  sz.total = out.size();

  auto decoded = decode_v1(out, "<encoded>");
  if (!decoded) return Error{"v1 codec: internal error, the encoded file does not decode: " + decoded.error().message};
  result.decoded = std::move(*decoded);
  result.decoded.topology.material.name = t.material.name;
  result.decoded.topology.material.diffuse = t.material.diffuse;
  result.error = reconstruction_error(D, result.decoded.pca);
  result.components = best.n;
  result.coefficient_step_mm = best.step;
  if (params.max_error_mm > 0 && result.error.max_mm > params.max_error_mm) result.bound_met = false;
  if (params.kg_percent > 0 && result.error.kg_percent > params.kg_percent) result.bound_met = false;
  result.bytes = std::move(out);
  result.seconds = seconds_since(t0);
  report(progress, 1.0, "done");
  return result;
}

Expected<CompressedAnimation> decode_v1(const std::string& bytes, const std::string& path) {
  auto fail = [&](size_t at, const std::string& what) { return Error{path + ": byte " + std::to_string(at) + ": " + what}; };
  if (!is_v1(bytes)) return fail(0, "not a .3ba v1 file (wrong magic)");
  if (bytes.size() < 12) return fail(8, "truncated before the version");
  const uint32_t version = get<uint32_t>(bytes.data() + 8);
  if (version != kVersion) return fail(8, "version " + std::to_string(version) + " is not supported (this reader knows 1)");
  struct Sec {
    size_t at;
    std::string data;
  };
  std::map<std::string, Sec> secs;
  size_t pos = 12;
  bool ended = false;
  Header h;
  while (!ended) {
    if (bytes.size() - pos < 28) return fail(pos, "truncated section header");
    const std::string tag = bytes.substr(pos, 4);
    const uint32_t flags = get<uint32_t>(bytes.data() + pos + 4);
    const uint64_t raw = get<uint64_t>(bytes.data() + pos + 8), stored = get<uint64_t>(bytes.data() + pos + 16);
    const uint32_t crc = get<uint32_t>(bytes.data() + pos + 24);
    const size_t at = pos;
    pos += 28;
    if (stored > bytes.size() - pos) {
      return fail(at, "section '" + tag + "' says " + std::to_string(stored) + " bytes but " + std::to_string(bytes.size() - pos) + " remain (truncated?)");
    }
    if (crc32(bytes.data() + pos, size_t(stored)) != crc) return fail(at, "section '" + tag + "' fails its checksum (corrupt file)");
    if (flags > 1) return fail(at, "section '" + tag + "' has unknown flags " + std::to_string(flags));
    if (secs.count(tag)) return fail(at, "section '" + tag + "' appears twice");
    if (secs.empty() && tag != "HEAD") return fail(at, "the first section is '" + tag + "', not HEAD");
    std::string data;
    if (flags == 1) {
      // Bound the inflated size before allocating: by the format's limits and a plausible ratio.
      const unsigned long long declared = ZSTD_getFrameContentSize(bytes.data() + pos, size_t(stored));
      if (declared == ZSTD_CONTENTSIZE_ERROR || declared == ZSTD_CONTENTSIZE_UNKNOWN || declared != raw) {
        return fail(at, "section '" + tag + "' is not a zstd frame of the declared size");
      }
      if (raw > 1024 * stored + (1u << 20) || raw > (uint64_t(1) << 32)) return fail(at, "section '" + tag + "' claims an implausible inflated size " + std::to_string(raw));
      data.resize(size_t(raw));
      const size_t n = ZSTD_decompress(data.data(), data.size(), bytes.data() + pos, size_t(stored));
      if (ZSTD_isError(n) || n != raw) return fail(at, "section '" + tag + "' does not decompress");
    } else {
      if (raw != stored) return fail(at, "section '" + tag + "' has different raw and stored sizes but is not compressed");
      data = bytes.substr(pos, size_t(stored));
    }
    pos += size_t(stored);
    if (tag == "HEAD") {
      if (data.size() != Header::kBytes) return fail(at, "header section has " + std::to_string(data.size()) + " bytes, expected " + std::to_string(Header::kBytes));
      h = Header::parse(data.data());
      if (h.frames == 0 || h.frames > kMaxFrames) return fail(at, "frame count " + std::to_string(h.frames) + " out of range");
      if (h.vertices == 0 || h.vertices > kMaxVertices) return fail(at, "vertex count " + std::to_string(h.vertices) + " out of range");
      if (h.components > std::min<uint64_t>({kMaxComponents, 3 * uint64_t(h.frames), uint64_t(h.vertices)})) return fail(at, "component count " + std::to_string(h.components) + " out of range");
      if (h.triangles > kMaxTriangles) return fail(at, "triangle count " + std::to_string(h.triangles) + " out of range");
      if (h.uvs > 3 * uint64_t(h.triangles)) return fail(at, "more texture coordinates than triangle corners");
      if (h.unit != 0) return fail(at, "unknown unit code " + std::to_string(h.unit));
      if (h.uvs > 0 && (h.uv_bits < 8 || h.uv_bits > 16)) return fail(at, "UV bit depth " + std::to_string(h.uv_bits) + " out of range");
      if (!(std::isfinite(h.fps) && h.fps > 0 && h.fps <= 10000)) return fail(at, "frame rate out of range");
      if (!(std::isfinite(h.coefficient_step_mm) && h.coefficient_step_mm > 0)) return fail(at, "coefficient step is not a positive number");
    }
    if (tag == "END ") ended = true;
    secs[tag] = Sec{at, std::move(data)};
  }
  if (pos != bytes.size()) return fail(pos, std::to_string(bytes.size() - pos) + " bytes after the END section");
  for (const char* need : {"MEAN", "BSTP", "BASI", "COEF", "TRIS"}) {
    if (!secs.count(need)) return fail(pos, std::string("missing section '") + need + "'");
  }
  const uint64_t F = h.frames, V = h.vertices, n = h.components, T = h.triangles, U = h.uvs;
  CompressedAnimation c;
  c.fps = h.fps;
  const Sec& mean = secs["MEAN"];
  if (mean.data.size() != 12 * F) return fail(mean.at, "mean trajectory has " + std::to_string(mean.data.size()) + " bytes, expected " + std::to_string(12 * F));
  c.pca.mean.resize(Eigen::Index(3 * F));
  std::memcpy(c.pca.mean.data(), mean.data.data(), mean.data.size());
  if (!c.pca.mean.allFinite()) return fail(mean.at, "mean trajectory has NaN or infinity");
  const Sec& bstp = secs["BSTP"];
  if (bstp.data.size() != 4 * n) return fail(bstp.at, "basis steps have " + std::to_string(bstp.data.size()) + " bytes, expected " + std::to_string(4 * n));
  std::vector<float> bstep(static_cast<size_t>(n));
  std::memcpy(bstep.data(), bstp.data.data(), bstp.data.size());
  for (float s : bstep) {
    if (!(std::isfinite(s) && s > 0)) return fail(bstp.at, "a basis step is not a positive number");
  }
  // Every coded value costs at least ~0.02 bits in the range coder: more values than that is a lie.
  const Sec& basi = secs["BASI"];
  const Sec& coef = secs["COEF"];
  if (3 * F * n > 400 * basi.data.size() + 4096) return fail(basi.at, "basis of " + std::to_string(3 * F) + " x " + std::to_string(n) + " cannot fit in " + std::to_string(basi.data.size()) + " bytes");
  if (n * V > 400 * coef.data.size() + 4096) return fail(coef.at, "coefficients of " + std::to_string(n) + " x " + std::to_string(V) + " cannot fit in " + std::to_string(coef.data.size()) + " bytes");
  const Sec& tris = secs["TRIS"];
  if (T > 2 * tris.data.size() + 16) return fail(tris.at, std::to_string(T) + " triangles cannot fit in " + std::to_string(tris.data.size()) + " bytes");
  std::vector<unsigned int> idx(size_t(3 * T));
  if (T > 0 && meshopt_decodeIndexBuffer(idx.data(), idx.size(), 4, reinterpret_cast<const unsigned char*>(tris.data.data()), tris.data.size()) != 0) {
    return fail(tris.at, "triangle indices do not decode");
  }
  c.topology.F.resize(Eigen::Index(T), 3);
  for (size_t i = 0; i < idx.size(); ++i) {
    if (idx[i] >= V) return fail(tris.at, "triangle " + std::to_string(i / 3) + " refers to vertex " + std::to_string(idx[i]) + " of " + std::to_string(V));
    c.topology.F.data()[i] = int32_t(idx[i]);
  }
  c.topology.source_polygon_count = int64_t(T);
  if (U > 0) {
    if (!secs.count("UVS ")) return fail(pos, "texture coordinates announced but their section is missing");
    const Sec& uvs = secs["UVS "];
    if (uvs.data.size() < 16) return fail(uvs.at, "UV section too short");
    // Each corner costs at least one coded decision, each unused UV two values.
    if (3 * T + 2 * U > 400 * uvs.data.size() + 4096) return fail(uvs.at, "texture coordinates cannot fit the section");
    const float umin = get<float>(uvs.data.data()), umax = get<float>(uvs.data.data() + 4);
    const float vmin = get<float>(uvs.data.data() + 8), vmax = get<float>(uvs.data.data() + 12);
    std::vector<std::array<int32_t, 2>> qv;
    if (!decode_uvs(uvs.data.substr(16), c.topology.F, int64_t(V), int64_t(U), h.uv_bits, c.topology.FUV, qv)) {
      return fail(uvs.at, "texture coordinate stream is corrupt");
    }
    const double levels = double((1u << h.uv_bits) - 1);
    c.topology.UV.resize(Eigen::Index(U), 2);
    for (uint64_t i = 0; i < U; ++i) {
      c.topology.UV(Eigen::Index(i), 0) = float(umin + (umax - umin) * (qv[size_t(i)][0] / levels));
      c.topology.UV(Eigen::Index(i), 1) = float(vmin + (vmax - vmin) * (qv[size_t(i)][1] / levels));
    }
    if (!c.topology.UV.allFinite()) return fail(uvs.at, "texture coordinates are not finite");
  }
  if (secs.count("HPQ1")) {
    const Sec& hp = secs["HPQ1"];
    // Cheap before decoding: every frame costs at least 7 range-coded values.
    if (hp.data.size() < 16 + F / 64) return fail(hp.at, "head track is too short for " + std::to_string(F) + " frames");
    const std::string why = decode_head_track(hp.data, F, c.head_poses);
    if (!why.empty()) return fail(hp.at, why);
  } else if (secs.count("HPOS")) {
    // The first layout of the head track (raw float64), still read.
    const Sec& hp = secs["HPOS"];
    if (hp.data.size() != 96 * F) return fail(hp.at, "head track has " + std::to_string(hp.data.size()) + " bytes, expected " + std::to_string(96 * F));
    for (uint64_t f = 0; f < F; ++f) {
      Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
      for (int r = 0; r < 3; ++r)
        for (int col = 0; col < 4; ++col) T(r, col) = get<double>(hp.data.data() + 96 * f + 8 * (4 * r + col));
      const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
      if (!T.allFinite() || (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-4 || R.determinant() < 0)
        return fail(hp.at, "head pose of frame " + std::to_string(f) + " is not a rigid motion");
      c.head_poses.push_back(T);
    }
  }
  if (h.has_texture) {
    if (!secs.count("TEXR")) return fail(pos, "texture announced but missing");
    const std::string& tex = secs["TEXR"].data;
    c.topology.material.texture_data.assign(tex.begin(), tex.end());
  }
  MatrixXiR B(static_cast<Eigen::Index>(3 * F), static_cast<Eigen::Index>(n));
  if (!decode_basis(basi.data, B)) return fail(basi.at, "basis stream is corrupt");
  MatrixXiR Q(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(V));
  const Order order = make_order(c.topology.F, int64_t(V));
  if (!decode_coefficients(coef.data, order, Q)) return fail(coef.at, "coefficient stream is corrupt");
  c.pca.basis = dequantise_basis(B, bstep);
  c.pca.coeffs = Q.cast<float>() * h.coefficient_step_mm;
  c.topology.V = frame_of(pca_reconstruct(PcaBasis{c.pca.mean.head(3), c.pca.basis.topRows(3), c.pca.coeffs}), 0);
  return c;
}

}  // namespace meshreel
