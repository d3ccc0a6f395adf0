// Depth frames: back-projection through the pinhole model and 16-bit image I/O (OpenCV imgcodecs).
#include "meshreel/depth_frame.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <thread>

namespace meshreel {

void camera_to_view(MatrixX3f& rows) {
  rows.col(1) = -rows.col(1);
  rows.col(2) = -rows.col(2);
}
void camera_to_view(Mesh& mesh) {
  camera_to_view(mesh.V);
  camera_to_view(mesh.N);
}
void camera_to_view(PointCloud& cloud) {
  camera_to_view(cloud.P);
  camera_to_view(cloud.N);
}


OrganizedPointCloud back_project(const DepthFrame& frame, const BackProjectParams& params) {
  OrganizedPointCloud out;
  back_project(frame, params, out);
  return out;
}

namespace {

// x86-64 builds target the 2003 baseline (SSE2); where the compiler can, the row loop below is also built for
// AVX2 and the better one is picked when the program loads (2.7x on the EPYC this was tuned on). No FMA
// clone: a fused multiply-add rounds differently, and the result must not depend on the processor.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && defined(__linux__)
#define MESHREEL_ROW_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define MESHREEL_ROW_CLONES
#endif

// Bitwise select (mask all ones or all zeros): what a ternary on floats means, written so the compiler keeps
// the loop branch-free and vectorises it (it turns `cond ? a : b` on a combined condition into a jump).
inline float pick(uint32_t mask, float a, float b) {
  uint32_t ua, ub;
  std::memcpy(&ua, &a, sizeof ua);
  std::memcpy(&ub, &b, sizeof ub);
  const uint32_t r = (ua & mask) | (ub & ~mask);
  float f;
  std::memcpy(&f, &r, sizeof f);
  return f;
}
inline uint32_t mask_of(bool c) { return 0u - static_cast<uint32_t>(c); }

// All ones when neighbour depth zn counts for the point at depth zc: measured, and not across a depth jump.
// A point with a neighbour that does not count is on the boundary (the image border reads as missing).
inline uint32_t counts(float zn, float zc, float disc) {
  return mask_of((zn > 0.0f) & (std::abs(zn - zc) <= disc * zc));
}

// The "all four neighbours count" flags alone, for back-projection without normals.
MESHREEL_ROW_CLONES
void inner_of_row(int cols, float disc, const float* __restrict z, const float* __restrict za,
                  const float* __restrict zb, int32_t* __restrict inner_out) {
  for (int i = 0; i < cols; ++i) {
    const float zc = z[i];
    inner_out[i] = static_cast<int32_t>(counts(z[i + 1], zc, disc) & counts(z[i - 1], zc, disc) &
                                        counts(zb[i], zc, disc) & counts(za[i], zc, disc) & 1u);
  }
}

// Normals and the "all four neighbours count" flags of every sample of one row, missing samples included (their
// values are not used), with no branch. z, za, zb: the row and the rows above and below, each readable at
// [-1, cols] (0 there); rx: the column rays, likewise; ry, ry_above, ry_below: the three row rays.
// -fno-math-errno (src/core/CMakeLists.txt) lets the square roots vectorise.
MESHREEL_ROW_CLONES
void normals_of_row(int cols, const float* __restrict rx, float ry, float ry_above, float ry_below, float disc,
                    const float* __restrict z, const float* __restrict za, const float* __restrict zb,
                    float* __restrict nx_out, float* __restrict ny_out, float* __restrict nz_out,
                    int32_t* __restrict inner_out) {
  for (int i = 0; i < cols; ++i) {
    const float zc = z[i];
    const float zr = z[i + 1], zl = z[i - 1], zd = zb[i], zu = za[i];
    const uint32_t r = counts(zr, zc, disc), l = counts(zl, zc, disc), d = counts(zd, zc, disc), u = counts(zu, zc, disc);
    inner_out[i] = static_cast<int32_t>(r & l & d & u & 1u);
    const float rx_c = rx[i], rx_r = rx[i + 1], rx_l = rx[i - 1];
    const float cx = rx_c * zc, cy = ry * zc;
    // Central differences where both neighbours count, one-sided where one does (the missing end is the point
    // itself), zero where none does: dx = a - b with a and b picked per side, likewise dy.
    const float xa_z = pick(r, zr, zc), xa_r = pick(r, rx_r, rx_c);
    const float xb_z = pick(l, zl, zc), xb_r = pick(l, rx_l, rx_c);
    const float dxx = xa_r * xa_z - xb_r * xb_z, dxy = ry * xa_z - ry * xb_z, dxz = xa_z - xb_z;
    const float ya_z = pick(d, zd, zc), ya_r = pick(d, ry_below, ry);
    const float yb_z = pick(u, zu, zc), yb_r = pick(u, ry_above, ry);
    const float dyx = rx_c * ya_z - rx_c * yb_z, dyy = ya_r * ya_z - yb_r * yb_z, dyz = ya_z - yb_z;
    // n = dy x dx, or -c where that vanishes (no neighbour counts: the point faces the camera).
    const float nx = dyy * dxz - dyz * dxy, ny = dyz * dxx - dyx * dxz, nz = dyx * dxy - dyy * dxx;
    const float len = std::sqrt(nx * nx + ny * ny + nz * nz);
    const float clen = std::sqrt(cx * cx + cy * cy + zc * zc);
    const uint32_t flat = mask_of(!(len > 1e-12f));
    const float fx = pick(flat, -cx, nx), fy = pick(flat, -cy, ny), fz = pick(flat, -zc, nz);
    const float flen = pick(flat, clen, len);
    const float ux = fx / flen, uy = fy / flen, uz = fz / flen;
    const uint32_t away = mask_of(ux * cx + uy * cy + uz * zc > 0.0f);  // turned towards the camera
    nx_out[i] = pick(away, -ux, ux);
    ny_out[i] = pick(away, -uy, uy);
    nz_out[i] = pick(away, -uz, uz);
  }
}

// The sampled grid of a frame: column i is pixel u = i * stride, row j is pixel v = j * stride. Each loaded row
// holds the sample's depth in mm (0 where missing or out of range) with a zero on either side, so a neighbour
// off the image reads as missing without a bounds test.
struct SampleGrid {
  const DepthFrame& frame;
  int s = 1, cols = 0, rows = 0;
  float mm_per_unit = 1, disc = 0;
  // Raw values in [raw_min, raw_max] are the ones whose depth is in [min_depth_mm, max_depth_mm]: the test
  // on the float depth, done once for the 16-bit range rather than per pixel (raw_min > raw_max: none).
  uint32_t raw_min = 1, raw_max = 0;
  std::vector<float> ray_x, ray_y;  // (u - cx) / fx per column, (v - cy) / fy per row; 0 in the padding

  SampleGrid(const DepthFrame& f, const BackProjectParams& params) : frame(f) {
    const CameraIntrinsics& K = f.intrinsics;
    s = std::max(1, params.stride_px);
    cols = (f.width() - 1) / s + 1;
    rows = (f.height() - 1) / s + 1;
    mm_per_unit = static_cast<float>(1000.0 / f.depth_units_per_metre);
    disc = static_cast<float>(params.discontinuity_fraction);
    const float zmin = static_cast<float>(params.min_depth_mm), zmax = static_cast<float>(params.max_depth_mm);
    // raw * mm_per_unit never decreases as raw grows, so each bound is where a monotone test flips.
    const auto first_raw = [&](auto&& test) {  // the smallest raw >= 1 passing `test`, 65536 when none
      uint32_t lo = 1, hi = 65536;
      while (lo < hi) {
        const uint32_t mid = (lo + hi) / 2;
        if (test(static_cast<float>(mid) * mm_per_unit)) {
          hi = mid;
        } else {
          lo = mid + 1;
        }
      }
      return lo;
    };
    raw_min = first_raw([&](float d) { return d >= zmin; });
    raw_max = first_raw([&](float d) { return !(d <= zmax); }) - 1;
    ray_x.assign(static_cast<size_t>(cols) + 2, 0.0f);
    ray_y.assign(static_cast<size_t>(rows) + 2, 0.0f);
    for (int i = 0; i < cols; ++i) ray_x[size_t(i) + 1] = static_cast<float>((i * s - K.cx) / K.fx);
    for (int j = 0; j < rows; ++j) ray_y[size_t(j) + 1] = static_cast<float>((j * s - K.cy) / K.fy);
  }
  const uint16_t* raw_row(int j) const { return frame.depth.data() + static_cast<size_t>(j) * s * frame.width(); }
  int32_t count_row(int j) const {
    const uint16_t* __restrict raw = raw_row(j);
    const uint32_t lo = raw_min, span = raw_max - raw_min, step = static_cast<uint32_t>(s);
    if (raw_min > raw_max) return 0;
    int32_t n = 0;
    if (step == 1) {  // contiguous: the loop vectorises
      for (int i = 0; i < cols; ++i) n += (raw[i] - lo <= span) ? 1 : 0;
    } else {
      for (int i = 0; i < cols; ++i) n += (raw[i * step] - lo <= span) ? 1 : 0;
    }
    return n;
  }
  // Row j into z[0 .. cols + 1]; a row off the image is all zero.
  void load_row(int j, float* __restrict z) const {
    z[0] = z[cols + 1] = 0.0f;
    if (j < 0 || j >= rows || raw_min > raw_max) {
      std::fill(z + 1, z + cols + 1, 0.0f);
      return;
    }
    const uint16_t* __restrict raw = raw_row(j);
    const uint32_t lo = raw_min, span = raw_max - raw_min, step = static_cast<uint32_t>(s);
    const float scale = mm_per_unit;
    const auto load = [&](const uint32_t r) {
      return pick(mask_of(r - lo <= span), static_cast<float>(r) * scale, 0.0f);
    };
    if (step == 1) {  // contiguous: the loop vectorises
      for (int i = 0; i < cols; ++i) z[i + 1] = load(raw[i]);
    } else {
      for (int i = 0; i < cols; ++i) z[i + 1] = load(raw[i * step]);
    }
  }

  // Sampled rows [j0, j1): points, pixels, boundary flags and (kNormals) normals from point index first, and
  // point_at_pixel for the full-resolution rows they cover. Rows are independent given `first`, so bands of
  // rows can run on different threads and give the same bytes as one thread.
  template <bool kNormals>
  void project(int j0, int j1, int32_t first, OrganizedPointCloud& out) const {
    const int W = frame.width(), n = cols, step = s;
    const size_t pixel_begin = static_cast<size_t>(j0) * step * W;
    const size_t pixel_end = std::min(static_cast<size_t>(j1) * step, static_cast<size_t>(frame.height())) * W;
    // At stride 1 the loop below writes every pixel's entry; with subsampling the others are -1.
    if (step > 1) {
      std::fill(out.point_at_pixel.begin() + static_cast<std::ptrdiff_t>(pixel_begin),
                out.point_at_pixel.begin() + static_cast<std::ptrdiff_t>(pixel_end), -1);
    }
    float* __restrict P = out.cloud.P.data();
    float* __restrict N = kNormals ? out.cloud.N.data() : nullptr;
    int32_t* __restrict pixel_of_point = out.pixel_of_point.data();
    uint8_t* __restrict boundary = out.boundary.data();
    int32_t* __restrict point_at_pixel = out.point_at_pixel.data();
    const float* rx = ray_x.data() + 1;
    // Three rolling rows of depth (above, this, below), each loaded once, and one row of normals and flags.
    const size_t row = static_cast<size_t>(n) + 2;
    std::vector<float> buffer(6 * row);
    std::vector<int32_t> inner_buffer(row);
    float* above = buffer.data();
    float* here = above + row;
    float* below = here + row;
    float* __restrict nx = below + row;
    float* __restrict ny = nx + row;
    float* __restrict nz = ny + row;
    int32_t* __restrict inner = inner_buffer.data();
    load_row(j0 - 1, above);
    load_row(j0, here);
    int32_t k = first;
    for (int j = j0; j < j1; ++j) {
      load_row(j + 1, below);
      const float* z = here + 1;
      const float ry = ray_y[size_t(j) + 1];
      if constexpr (kNormals) {
        normals_of_row(n, rx, ry, ray_y[size_t(j)], ray_y[size_t(j) + 2], disc, z, above + 1, below + 1, nx, ny, nz,
                       inner);
      } else {
        inner_of_row(n, disc, z, above + 1, below + 1, inner);
      }
      int32_t* __restrict at_pixel = point_at_pixel + static_cast<size_t>(j) * step * W;
      const int32_t pixel_row = j * step * W;
      for (int i = 0; i < n; ++i) {
        const float zc = z[i];
        if (zc <= 0.0f) {
          at_pixel[i * step] = -1;
          continue;
        }
        at_pixel[i * step] = k;
        pixel_of_point[k] = pixel_row + i * step;
        boundary[k] = static_cast<uint8_t>(inner[i] ^ 1);
        float* p = P + 3 * static_cast<size_t>(k);
        p[0] = rx[i] * zc;
        p[1] = ry * zc;
        p[2] = zc;
        if constexpr (kNormals) {
          float* q = N + 3 * static_cast<size_t>(k);
          q[0] = nx[i];
          q[1] = ny[i];
          q[2] = nz[i];
        }
        ++k;
      }
      std::swap(above, here);
      std::swap(here, below);
    }
  }
};

}  // namespace

namespace {

void back_project_geometry(const DepthFrame& frame, const BackProjectParams& params, OrganizedPointCloud& out) {
  out.intrinsics = frame.intrinsics;
  // Every element of these is overwritten below, so resizing (not clearing) keeps last frame's pages.
  out.cloud.C.resize(0, 3);
  out.cloud.confidence.resize(0);
  const int W = frame.width(), H = frame.height();
  if (W <= 0 || H <= 0 || frame.depth.size() != static_cast<size_t>(W) * static_cast<size_t>(H)) {
    out.cloud = PointCloud{};
    return;
  }
  // Pass 1 counts the samples of each row, so pass 2 knows where every row's points start and writes points,
  // boundary flags and normals straight into their final arrays (one band of rows per thread when asked for
  // more than one). Pass 2 is a handful of vectorised float operations per pixel on three rolling rows of
  // depth: the <= 2 ms per 640x480 frame that live capture needs (docs/benchmarks.md). No scratch image: on
  // this class of machine page faults on fresh megabytes cost more than the arithmetic, which is also why a
  // capture loop should pass the same `out` every frame.
  const SampleGrid grid(frame, params);
  std::vector<int32_t> row_start(static_cast<size_t>(grid.rows) + 1, 0);
  for (int j = 0; j < grid.rows; ++j) row_start[size_t(j) + 1] = row_start[size_t(j)] + grid.count_row(j);
  const int32_t count = row_start.back();
  out.point_at_pixel.resize(static_cast<size_t>(W) * static_cast<size_t>(H));
  out.pixel_of_point.resize(static_cast<size_t>(count));
  out.boundary.resize(static_cast<size_t>(count));
  // Eigen's resize() frees and allocates whenever the size changes, and a live frame's point count changes
  // every frame: a fresh 3 MB block costs ~10 ms of page faults here. conservativeResize() reallocates in
  // place (glibc shrinks a block where it is and grows a large one with mremap), so the pages stay. Copying
  // the old contents is wasted work, but it is what keeps them.
  out.cloud.P.conservativeResize(count, 3);
  if (params.estimate_normals) {
    out.cloud.N.conservativeResize(count, 3);
  } else {
    out.cloud.N.resize(0, 3);
  }

  const auto band = [&](int j0, int j1) {
    if (params.estimate_normals) {
      grid.project<true>(j0, j1, row_start[size_t(j0)], out);
    } else {
      grid.project<false>(j0, j1, row_start[size_t(j0)], out);
    }
  };
  int threads = params.threads;
  if (threads <= 0) {
    // Below ~100k samples a thread's start costs more than it saves.
    const int hw = static_cast<int>(std::thread::hardware_concurrency());
    threads = static_cast<int64_t>(grid.rows) * grid.cols >= 100000 ? std::max(1, hw) : 1;
  }
  threads = std::clamp(threads, 1, std::max(1, grid.rows));
  if (threads == 1) {
    band(0, grid.rows);
    return;
  }
  // Bands of equal point counts, not equal rows: a face fills the middle rows only.
  std::vector<int> cut(static_cast<size_t>(threads) + 1, grid.rows);
  cut[0] = 0;
  for (int t = 1; t < threads; ++t) {
    const int32_t target = static_cast<int32_t>(static_cast<int64_t>(count) * t / threads);
    cut[size_t(t)] = static_cast<int>(std::lower_bound(row_start.begin(), row_start.end(), target) - row_start.begin());
    cut[size_t(t)] = std::clamp(cut[size_t(t)], cut[size_t(t) - 1], grid.rows);
  }
  std::vector<std::thread> helpers;
  helpers.reserve(static_cast<size_t>(threads) - 1);
  for (int t = 1; t < threads; ++t) helpers.emplace_back(band, cut[size_t(t)], cut[size_t(t) + 1]);
  band(cut[0], cut[1]);
  for (std::thread& h : helpers) h.join();
}

}  // namespace

void back_project(const DepthFrame& frame, const BackProjectParams& params, OrganizedPointCloud& out) {
  back_project_geometry(frame, params, out);
  const ColorImage& c = frame.color;
  // Registered colour: each point takes its own pixel's. An image of another size is not registered to this
  // depth image, and no colour is better than the wrong one (readers refuse such pairs with a message).
  if (c.empty() || c.width != frame.width() || c.height != frame.height() ||
      c.rgb.size() != size_t(c.width) * size_t(c.height) * 3 || out.pixel_of_point.empty()) {
    return;
  }
  const int64_t n = static_cast<int64_t>(out.pixel_of_point.size());
  out.cloud.C.resize(n, 3);
  for (int64_t i = 0; i < n; ++i) {
    const uint8_t* px = c.rgb.data() + size_t(out.pixel_of_point[size_t(i)]) * 3;
    out.cloud.C.row(i) << px[0] / 255.0f, px[1] / 255.0f, px[2] / 255.0f;
  }
}

Expected<DepthFrame> read_depth_image(const std::string& path, const CameraIntrinsics& intrinsics,
                                      double depth_units_per_metre) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return Error{path + ": no such file"};
  if (!(depth_units_per_metre > 0.0)) return Error{path + ": depth scale must be positive"};
  cv::Mat img;
  try {
    img = cv::imread(path, cv::IMREAD_UNCHANGED | cv::IMREAD_ANYDEPTH);
  } catch (const cv::Exception& e) {
    return Error{path + ": cannot decode image: " + e.what()};
  }
  if (img.empty()) return Error{path + ": cannot decode image (not a PNG/TIFF?)"};
  if (img.channels() != 1)
    return Error{path + ": depth image must have 1 channel, found " + std::to_string(img.channels())};
  if (img.depth() != CV_16U) {
    const char* what = img.depth() == CV_8U ? "8-bit" : img.depth() == CV_32F ? "32-bit float" : "non-16-bit";
    return Error{path + ": depth image must be 16-bit unsigned, found " + what};
  }
  DepthFrame f;
  f.intrinsics = intrinsics;
  f.intrinsics.width = img.cols;
  f.intrinsics.height = img.rows;
  f.depth_units_per_metre = depth_units_per_metre;
  f.depth.resize(static_cast<size_t>(img.cols) * img.rows);
  for (int v = 0; v < img.rows; ++v) {
    const uint16_t* row = img.ptr<uint16_t>(v);
    std::copy(row, row + img.cols, f.depth.begin() + static_cast<std::ptrdiff_t>(v) * img.cols);
  }
  return f;
}

namespace {

// Encodes by the extension into a temporary file beside `path` (same extension, which picks the codec), then
// renames it over `path`: a failed write leaves the old file.
Status write_image_atomically(const std::string& path, const cv::Mat& img) {
  // A temporary name of this process and call: two writers of one path (two processes, two threads) must not
  // share it, or one renames the other's half-written file.
  static std::atomic<uint64_t> counter{0};
  const std::string tmp = path + ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter++) +
                          std::filesystem::path(path).extension().string();
  bool ok = false;
  try {
    ok = cv::imwrite(tmp, img);
  } catch (const cv::Exception& e) {
    return Error{path + ": cannot write: " + e.what()};
  }
  if (!ok) return Error{path + ": cannot write (not a .png or .jpg name?)"};
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) return Error{path + ": cannot rename temporary file: " + ec.message()};
  return Status::Ok();
}

}  // namespace

namespace {

// An 8-bit image OpenCV decoded (BGR order, 1, 3 or 4 channels) as RGB; `what` names it in errors.
Expected<ColorImage> to_rgb(const cv::Mat& img, const std::string& what) {
  if (img.empty()) return Error{what + ": cannot decode image (not a PNG, JPEG or TIFF?)"};
  if (img.depth() != CV_8U)
    return Error{what + ": colour image must be 8-bit, found " + std::string(img.depth() == CV_16U ? "16-bit" : "non-8-bit")};
  cv::Mat rgb;
  switch (img.channels()) {
    case 1: cv::cvtColor(img, rgb, cv::COLOR_GRAY2RGB); break;
    case 3: cv::cvtColor(img, rgb, cv::COLOR_BGR2RGB); break;
    case 4: cv::cvtColor(img, rgb, cv::COLOR_BGRA2RGB); break;
    default: return Error{what + ": colour image with " + std::to_string(img.channels()) + " channels"};
  }
  ColorImage out;
  out.width = rgb.cols;
  out.height = rgb.rows;
  out.rgb.resize(size_t(rgb.cols) * size_t(rgb.rows) * 3);
  for (int v = 0; v < rgb.rows; ++v)
    std::copy(rgb.ptr<uint8_t>(v), rgb.ptr<uint8_t>(v) + size_t(rgb.cols) * 3, out.rgb.begin() + std::ptrdiff_t(v) * rgb.cols * 3);
  return out;
}

// Sensor frames and textures are stored as their pixels lie: an EXIF orientation tag must not turn colour
// against depth, or a texture against its UVs (the photogrammetry head in ../shared/data carries a wrong one).
constexpr int kColorFlags = cv::IMREAD_UNCHANGED | cv::IMREAD_ANYDEPTH | cv::IMREAD_IGNORE_ORIENTATION;

}  // namespace

Expected<ColorImage> read_color_image(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return Error{path + ": no such file"};
  try {
    return to_rgb(cv::imread(path, kColorFlags), path);
  } catch (const cv::Exception& e) {
    return Error{path + ": cannot decode image: " + e.what()};
  }
}

Expected<ColorImage> decode_color_image(const std::vector<unsigned char>& bytes, const std::string& what) {
  if (bytes.empty()) return Error{what + ": no image bytes"};
  try {
    return to_rgb(cv::imdecode(bytes, kColorFlags), what);
  } catch (const cv::Exception& e) {
    return Error{what + ": cannot decode image: " + e.what()};
  }
}

Status write_depth_png(const std::string& path, const DepthFrame& frame) {
  if (frame.depth.size() != static_cast<size_t>(frame.width()) * frame.height() || frame.width() <= 0)
    return Error{path + ": depth frame has inconsistent size"};
  return write_image_atomically(path, cv::Mat(frame.height(), frame.width(), CV_16UC1, const_cast<uint16_t*>(frame.depth.data())));
}

Status write_color_image(const std::string& path, const ColorImage& image) {
  if (image.width <= 0 || image.height <= 0 || image.rgb.size() != size_t(image.width) * size_t(image.height) * 3)
    return Error{path + ": colour image has inconsistent size"};
  // OpenCV's channel order is BGR.
  cv::Mat rgb(image.height, image.width, CV_8UC3, const_cast<uint8_t*>(image.rgb.data())), bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  return write_image_atomically(path, bgr);
}

}  // namespace meshreel
