// Image-sequence sources and back-projection against real frames from ../shared/data.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "meshreel/animation_io.h"
#include "meshreel/capture/depth_source.h"
#include "test_env.h"

namespace meshreel::capture {
namespace {

namespace fs = std::filesystem;
const std::string kData = std::string(MESHREEL_SHARED_DATA_DIR) + "/depth-frames";

TEST(ImageSequence, NaturalOrder) {
  std::vector<std::string> v = {"f10.png", "f2.png", "f1.png", "f02b.png", "a.png"};
  std::sort(v.begin(), v.end(), natural_less);
  EXPECT_EQ(v, (std::vector<std::string>{"a.png", "f1.png", "f2.png", "f02b.png", "f10.png"}));
  EXPECT_FALSE(natural_less("x7", "x7"));
}

TEST(ImageSequence, ParsesSourcesAndIntrinsics) {
  auto s = parse_source_spec("device");
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s->kind, SourceKind::Device);
  EXPECT_TRUE(s->location.empty());
  s = parse_source_spec("device:1d27/0601@2/3");
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s->location, "1d27/0601@2/3");
  EXPECT_EQ(parse_source_spec("oni:a.oni")->kind, SourceKind::OniFile);
  EXPECT_EQ(parse_source_spec("images:dir")->kind, SourceKind::Images);
  EXPECT_EQ(parse_source_spec("virtual:head.obj")->kind, SourceKind::Virtual);
  EXPECT_FALSE(parse_source_spec("webcam").ok());
  EXPECT_FALSE(parse_source_spec("oni:").ok());
  auto K = parse_intrinsics("525,526,319.5,239.5");
  ASSERT_TRUE(K.ok());
  EXPECT_EQ(K->fy, 526);
  EXPECT_FALSE(parse_intrinsics("525,525,319.5").ok());
  EXPECT_FALSE(parse_intrinsics("a,b,c,d").ok());
}

// LZF (liblzf) decompression, for PCL's binary_compressed .pcd.
std::vector<uint8_t> lzf_decompress(const uint8_t* in, size_t n, size_t out_size) {
  std::vector<uint8_t> out;
  out.reserve(out_size);
  size_t i = 0;
  while (i < n) {
    unsigned ctrl = in[i++];
    if (ctrl < 32) {
      for (unsigned k = 0; k <= ctrl && i < n; ++k) out.push_back(in[i++]);
    } else {
      size_t len = ctrl >> 5;
      if (len == 7) len += in[i++];
      const size_t back = ((ctrl & 0x1f) << 8) + in[i++] + 1;
      if (back > out.size()) return {};
      size_t ref = out.size() - back;
      for (size_t k = 0; k < len + 2; ++k) out.push_back(out[ref + k]);
    }
  }
  return out;
}

TEST(ImageSequence, PclFrameBackProjectsLikeItsOrganizedPcd) {
  const std::string dir = kData + "/pcl-grabber";
  const std::string pcd = dir + "/frame_20121214T142255.814212.pcd";
  if (!fs::exists(pcd)) GTEST_SKIP() << "shared data absent: " << pcd;
  std::ifstream f(pcd, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  const size_t data_at = bytes.find("DATA binary_compressed\n");
  ASSERT_NE(data_at, std::string::npos);
  const auto* p = reinterpret_cast<const uint8_t*>(bytes.data() + data_at + 23);
  uint32_t csize = 0, usize = 0;
  std::memcpy(&csize, p, 4);
  std::memcpy(&usize, p + 4, 4);
  const int W = 640, H = 480, N = W * H;
  ASSERT_EQ(usize, static_cast<uint32_t>(N * 16));  // x y z rgba, 4 bytes each, stored field by field
  const std::vector<uint8_t> raw = lzf_decompress(p + 8, csize, usize);
  ASSERT_EQ(raw.size(), usize);
  const float* X = reinterpret_cast<const float*>(raw.data());
  const float* Y = X + N;
  const float* Z = Y + N;

  // The intrinsics of the .xml beside the frame (PCL's grabber computes x = (u - 320) z / 525).
  CameraIntrinsics K;
  K.fx = K.fy = 525;
  K.cx = 320;
  K.cy = 240;
  auto frame = read_depth_image(dir + "/frame_20121214T142255.814212_depth.tiff", K, 1000);
  ASSERT_TRUE(frame.ok()) << frame.error().message;
  const OrganizedPointCloud pc = back_project(*frame);
  int64_t compared = 0, both_missing = 0, mismatch_valid = 0;
  double worst_mm = 0;
  for (int px = 0; px < N; ++px) {
    const bool ref_valid = std::isfinite(Z[px]);
    const int32_t i = pc.point_at_pixel[static_cast<size_t>(px)];
    if (!ref_valid && i < 0) {
      ++both_missing;
      continue;
    }
    if (ref_valid != (i >= 0)) {
      ++mismatch_valid;
      continue;
    }
    const Eigen::Vector3f ref(X[px] * 1000.f, Y[px] * 1000.f, Z[px] * 1000.f);
    const Eigen::Vector3f d = pc.cloud.P.row(i).transpose() - ref;
    worst_mm = std::max(worst_mm, static_cast<double>(d.norm()));
    ++compared;
  }
  EXPECT_GT(compared, 200000);
  EXPECT_EQ(mismatch_valid, 0);
  EXPECT_LT(worst_mm, 1.0) << "over " << compared << " points";
  RecordProperty("worst_mm", std::to_string(worst_mm));
}

TEST(ImageSequence, TumDepthAtScale5000LandsInMetres) {
  const std::string dir = kData + "/tum";
  if (!fs::exists(dir)) GTEST_SKIP() << "shared data absent: " << dir;
  SourceSpec spec;
  spec.kind = SourceKind::Images;
  spec.location = dir;
  spec.intrinsics = parse_intrinsics("517.3,516.5,318.6,255.3").value();
  spec.depth_units_per_metre = 5000;
  auto src = open_depth_source(spec);
  ASSERT_TRUE(src.ok()) << src.error().message;
  EXPECT_EQ((*src)->info().frame_count.value_or(0), 1);  // TUM_color.png is skipped (name lacks "depth")
  auto f = (*src)->next_frame(1000);
  ASSERT_TRUE(f.ok() && f->has_value());
  const OrganizedPointCloud pc = back_project(**f);
  ASSERT_GT(pc.cloud.size(), 100000);
  // An indoor desk scene from a Kinect: depths between 0.4 m and 5 m, median around 1-3 m. At scale 1000 the
  // same values would read five times as far.
  std::vector<float> z(static_cast<size_t>(pc.cloud.size()));
  for (Eigen::Index i = 0; i < pc.cloud.size(); ++i) z[static_cast<size_t>(i)] = pc.cloud.P(i, 2);
  std::nth_element(z.begin(), z.begin() + static_cast<std::ptrdiff_t>(z.size() / 2), z.end());
  const float median = z[z.size() / 2];
  EXPECT_GT(median, 700.f);
  EXPECT_LT(median, 3000.f);
  EXPECT_GE(pc.cloud.P.col(2).minCoeff(), 300.f);
  EXPECT_LE(pc.cloud.P.col(2).maxCoeff(), 10000.f);
  const int u = 320, v = 240;
  EXPECT_NEAR((*f)->depth_mm(u, v), (*f)->raw(u, v) / 5.0, 1e-9);
  ASSERT_FALSE((*src)->next_frame(1000)->has_value());
}

TEST(ImageSequence, EightBitPngAndMissingIntrinsicsAreClearErrors) {
  const fs::path dir = fs::path(test::temp_dir()) / "eight";
  fs::create_directories(dir);
  cv::Mat img(48, 64, CV_8UC1, cv::Scalar(100));
  ASSERT_TRUE(cv::imwrite((dir / "depth_0.png").string(), img));
  SourceSpec spec;
  spec.kind = SourceKind::Images;
  spec.location = dir.string();
  auto no_k = open_depth_source(spec);
  ASSERT_FALSE(no_k.ok());
  EXPECT_NE(no_k.error().message.find("intrinsics missing"), std::string::npos) << no_k.error().message;
  spec.intrinsics = CameraIntrinsics{};
  auto eight = open_depth_source(spec);
  ASSERT_FALSE(eight.ok());
  EXPECT_NE(eight.error().message.find("8-bit"), std::string::npos) << eight.error().message;
  EXPECT_NE(eight.error().message.find("depth_0.png"), std::string::npos);
  spec.location = (dir / "nothing-here").string();
  EXPECT_FALSE(open_depth_source(spec).ok());
}

TEST(ImageSequence, RedwoodFramesInOrder) {
  const std::string dir = kData + "/redwood";
  if (!fs::exists(dir)) GTEST_SKIP() << "shared data absent: " << dir;
  auto files = list_depth_images(dir);
  ASSERT_TRUE(files.ok());
  ASSERT_EQ(files->size(), 5u);
  EXPECT_EQ(fs::path(files->front()).filename(), "00000.png");
  EXPECT_EQ(fs::path(files->back()).filename(), "00004.png");
}

}  // namespace
}  // namespace meshreel::capture
