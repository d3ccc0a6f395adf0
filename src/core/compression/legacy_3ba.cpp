// The thesis .3ba layout (see include/meshreel/legacy_3ba.h and docs/formats.md). Follows the file of the
// thesis viewer, which stored the trajectory PCA of Vasa & Skala 2007 ("CODDYAC") uncompressed.
#include "meshreel/legacy_3ba.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <ostream>

#include "meshreel/io/atomic_file.h"

namespace meshreel {

namespace {

void put_i32(std::ostream& out, int64_t v) {
  const int32_t x = int32_t(v);
  out.write(reinterpret_cast<const char*>(&x), 4);
}

class Reader {
 public:
  Reader(const std::string& bytes, const std::string& path) : b_(bytes), path_(path) {}
  size_t pos() const { return pos_; }
  size_t left() const { return b_.size() - pos_; }
  Error fail(const std::string& what) const { return Error{path_ + ": byte " + std::to_string(pos_) + ": " + what}; }
  bool i32(int32_t& v) {
    if (left() < 4) return false;
    std::memcpy(&v, b_.data() + pos_, 4);
    pos_ += 4;
    return true;
  }
  void floats(float* dst, size_t n) {
    // n == 0 comes with an empty matrix's null data(): memcpy from or to null is undefined even for 0 bytes.
    if (n > 0) std::memcpy(dst, b_.data() + pos_, n * 4);
    pos_ += n * 4;
  }
  const char* data() const { return b_.data() + pos_; }
  void skip(size_t n) { pos_ += n; }

 private:
  const std::string& b_;
  const std::string& path_;
  size_t pos_ = 0;
};

}  // namespace

uint64_t legacy_3ba_size(int64_t frames, int64_t vertices, int64_t components, int64_t triangles, int64_t uvs) {
  const uint64_t L = uint64_t(3 * frames), n = uint64_t(components), V = uint64_t(vertices);
  return 4 + 4 * L + 8 + 4 * L * n + 8 + 4 * n * V + 4 + 24 * uint64_t(triangles) + 4 + 8 * uint64_t(uvs);
}

Status write_legacy_3ba(const std::string& path, const CompressedAnimation& c) {
  const PcaBasis& p = c.pca;
  if (p.basis.rows() != p.mean.size() || p.coeffs.rows() != p.basis.cols()) {
    return Error{path + ": inconsistent PCA matrices"};
  }
  if (p.mean.size() > INT32_MAX || p.coeffs.cols() > INT32_MAX) return Error{path + ": too large for the legacy layout"};
  const Mesh& t = c.topology;
  const bool uv = t.has_uvs();
  return write_file_atomically(path, [&](std::ostream& out) -> Status {
    put_i32(out, p.mean.size());
    out.write(reinterpret_cast<const char*>(p.mean.data()), std::streamsize(4 * p.mean.size()));
    put_i32(out, p.basis.rows());
    put_i32(out, p.basis.cols());
    out.write(reinterpret_cast<const char*>(p.basis.data()), std::streamsize(4 * p.basis.size()));
    put_i32(out, p.coeffs.rows());
    put_i32(out, p.coeffs.cols());
    out.write(reinterpret_cast<const char*>(p.coeffs.data()), std::streamsize(4 * p.coeffs.size()));
    put_i32(out, t.F.rows());
    std::vector<int32_t> corners(size_t(t.F.rows()) * 6);
    for (Eigen::Index f = 0; f < t.F.rows(); ++f) {
      for (int k = 0; k < 3; ++k) {
        corners[size_t(f) * 6 + size_t(2 * k)] = t.F(f, k);
        corners[size_t(f) * 6 + size_t(2 * k) + 1] = uv ? t.FUV(f, k) : -1;
      }
    }
    out.write(reinterpret_cast<const char*>(corners.data()), std::streamsize(4 * corners.size()));
    put_i32(out, uv ? t.UV.rows() : 0);
    if (uv) out.write(reinterpret_cast<const char*>(t.UV.data()), std::streamsize(4 * t.UV.size()));
    return Status::Ok();
  });
}

Expected<CompressedAnimation> parse_legacy_3ba(const std::string& bytes, const std::string& path) {
  Reader r(bytes, path);
  CompressedAnimation c;
  int32_t L = 0, rows = 0, cols = 0;
  if (!r.i32(L)) return r.fail("file too short for the mean trajectory length");
  if (L <= 0 || L % 3 != 0) return r.fail("mean trajectory length " + std::to_string(L) + " is not a positive multiple of 3");
  if (uint64_t(L) * 4 > r.left()) return r.fail("mean trajectory of " + std::to_string(L) + " floats does not fit the " + std::to_string(r.left()) + " bytes left");
  c.pca.mean.resize(L);
  r.floats(c.pca.mean.data(), size_t(L));
  if (!r.i32(rows) || !r.i32(cols)) return r.fail("truncated before the basis size");
  if (rows != L) return r.fail("basis has " + std::to_string(rows) + " rows, the mean trajectory " + std::to_string(L));
  if (cols < 0 || cols > L) return r.fail("basis has " + std::to_string(cols) + " columns (at most " + std::to_string(L) + ")");
  if (uint64_t(rows) * uint64_t(cols) * 4 > r.left()) return r.fail("basis of " + std::to_string(rows) + " x " + std::to_string(cols) + " floats does not fit the " + std::to_string(r.left()) + " bytes left");
  c.pca.basis.resize(rows, cols);
  r.floats(c.pca.basis.data(), size_t(rows) * size_t(cols));
  const int32_t n = cols;
  if (!r.i32(rows) || !r.i32(cols)) return r.fail("truncated before the coefficient size");
  if (rows != n) return r.fail("coefficients have " + std::to_string(rows) + " rows, the basis " + std::to_string(n) + " columns");
  if (cols <= 0) return r.fail("coefficients have " + std::to_string(cols) + " columns (vertices)");
  if (uint64_t(rows) * uint64_t(cols) * 4 > r.left()) return r.fail("coefficients of " + std::to_string(rows) + " x " + std::to_string(cols) + " floats do not fit the " + std::to_string(r.left()) + " bytes left");
  c.pca.coeffs.resize(rows, cols);
  r.floats(c.pca.coeffs.data(), size_t(rows) * size_t(cols));
  // Over the stored floats, not Eigen's allFinite(): that walks every column of a 0 x V matrix, and with no
  // components (a still animation) V is bounded only by the triangles below (fuzzing found 2^28 columns in
  // a 271-byte file: 38 s).
  auto finite = [](const float* p, size_t n) { return std::all_of(p, p + n, [](float x) { return std::isfinite(x); }); };
  if (!finite(c.pca.mean.data(), size_t(c.pca.mean.size())) || !finite(c.pca.basis.data(), size_t(c.pca.basis.size())) ||
      !finite(c.pca.coeffs.data(), size_t(c.pca.coeffs.size()))) {
    return Error{path + ": the matrices contain NaN or infinity"};
  }
  const int32_t V = cols;
  int32_t T = 0;
  if (!r.i32(T)) return r.fail("truncated before the triangle count");
  if (T < 0 || uint64_t(T) * 24 > r.left()) return r.fail(std::to_string(T) + " triangles do not fit the " + std::to_string(r.left()) + " bytes left");
  if (n == 0 && uint64_t(V) > 3 * uint64_t(T)) {
    return r.fail("no components and " + std::to_string(V) + " vertices, more than the " + std::to_string(T) +
                  " triangles can use (nothing else in the file says how many there are)");
  }
  const size_t corner_pos = r.pos();
  std::vector<int32_t> corners(size_t(T) * 6);
  if (!corners.empty()) std::memcpy(corners.data(), r.data(), corners.size() * 4);
  r.skip(corners.size() * 4);
  int32_t U = 0;
  if (!r.i32(U)) return r.fail("truncated before the texture-coordinate count");
  if (U < 0 || uint64_t(U) * 8 != r.left()) {
    return r.fail(std::to_string(U) + " texture coordinates (" + std::to_string(uint64_t(std::max(U, 0)) * 8) +
                  " bytes) but " + std::to_string(r.left()) + " bytes are left");
  }
  c.topology.F.resize(T, 3);
  if (U > 0) c.topology.FUV.resize(T, 3);
  for (int32_t f = 0; f < T; ++f) {
    for (int k = 0; k < 3; ++k) {
      const int32_t v = corners[size_t(f) * 6 + size_t(2 * k)], t = corners[size_t(f) * 6 + size_t(2 * k) + 1];
      const std::string at = path + ": byte " + std::to_string(corner_pos + (size_t(f) * 6 + size_t(2 * k)) * 4) + ": triangle " + std::to_string(f);
      if (v < 0 || v >= V) return Error{at + " refers to vertex " + std::to_string(v) + " of " + std::to_string(V)};
      if (U > 0 && (t < 0 || t >= U)) return Error{at + " refers to texture coordinate " + std::to_string(t) + " of " + std::to_string(U)};
      c.topology.F(f, k) = v;
      if (U > 0) c.topology.FUV(f, k) = t;
    }
  }
  c.topology.UV.resize(U, 2);
  if (U > 0) r.floats(c.topology.UV.data(), size_t(U) * 2);
  c.topology.source_polygon_count = T;
  c.topology.V = frame_of(pca_reconstruct(PcaBasis{c.pca.mean.head(3), c.pca.basis.topRows(3), c.pca.coeffs}), 0);
  return c;
}

Expected<CompressedAnimation> read_legacy_3ba(const std::string& path) {
  auto bytes = read_file_bytes(path);
  if (!bytes) return bytes.error();
  return parse_legacy_3ba(*bytes, path);
}

}  // namespace meshreel
