#include "meshreel/codec_v1.h"

#include <gtest/gtest.h>

#include <cstring>

#include <Eigen/Geometry>
#include <filesystem>

#include "compression/synthetic.h"
#include "meshreel/ict_sequence.h"
#include "meshreel/io/three_ba.h"
#include "meshreel/legacy_3ba.h"
#include "meshreel/compressed_animation.h"

namespace meshreel {
namespace {

TEST(CodecV1, MeetsMaxErrorBoundAndDecodesToWhatItReports) {
  const Animation a = test::rank_k_animation(24, 40, 6);
  CodecV1Params p;
  p.max_error_mm = 0.05;
  auto r = encode_v1(a, p);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_TRUE(r->bound_met);
  EXPECT_LE(r->error.max_mm, 0.05);
  auto back = decode_v1(r->bytes, "mem.3ba");
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back->pca.coeffs, r->decoded.pca.coeffs);
  EXPECT_EQ(back->pca.basis, r->decoded.pca.basis);
  // The index codec may rotate a triangle's corners (winding kept); each corner keeps its UV.
  ASSERT_EQ(back->topology.F.rows(), a.topology.F.rows());
  for (Eigen::Index t = 0; t < a.topology.F.rows(); ++t) {
    int rot = -1;
    for (int r = 0; r < 3; ++r) {
      if (back->topology.F(t, 0) == a.topology.F(t, r) && back->topology.F(t, 1) == a.topology.F(t, (r + 1) % 3) &&
          back->topology.F(t, 2) == a.topology.F(t, (r + 2) % 3)) rot = r;
    }
    ASSERT_GE(rot, 0) << "triangle " << t;
    for (int c = 0; c < 3; ++c) {
      const Eigen::RowVector2f want = a.topology.UV.row(a.topology.FUV(t, (c + rot) % 3));
      const Eigen::RowVector2f got = back->topology.UV.row(back->topology.FUV(t, c));
      EXPECT_LT((want - got).cwiseAbs().maxCoeff(), 1.0f / 65535) << "triangle " << t;
    }
  }
  const ReconstructionError e = reconstruction_error(trajectory_matrix(a), pca_reconstruct(back->pca));
  EXPECT_LE(e.max_mm, 0.05);
  // Smaller than the legacy layout at the same components.
  EXPECT_LT(r->bytes.size(), legacy_3ba_size(40, a.num_vertices(), r->components, a.topology.F.rows(), a.topology.UV.rows()));
}

TEST(CodecV1, CarriesTheHeadTrack) {
  Animation a = test::rank_k_animation(24, 12, 4);
  for (int64_t f = 0; f < a.num_frames(); ++f) {
    Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
    T.topLeftCorner<3, 3>() = Eigen::AngleAxisd(0.02 * double(f), Eigen::Vector3d(0.2, 1, 0.1).normalized()).toRotationMatrix();
    T.topRightCorner<3, 1>() = Eigen::Vector3d(1.5 * double(f), -2, 750);
    a.head_poses.push_back(T);
  }
  CodecV1Params p;
  p.max_error_mm = 0.05;
  auto r = encode_v1(a, p);
  ASSERT_TRUE(r.ok()) << r.error().message;
  auto back = decode_v1(r->bytes, "mem.3ba");
  ASSERT_TRUE(back.ok()) << back.error().message;
  ASSERT_EQ(back->head_poses.size(), a.head_poses.size());
  // Quantised (docs/formats.md, HPQ1): the rotation within 2e-5 (matrix entries), the translation within 0.5 um.
  for (size_t f = 0; f < a.head_poses.size(); ++f) {
    const Eigen::Matrix4d d = back->head_poses[f] - a.head_poses[f];
    const double rot = d.topLeftCorner<3, 3>().cwiseAbs().maxCoeff();
    const double mm = d.topRightCorner<3, 1>().cwiseAbs().maxCoeff();
    EXPECT_LT(rot, 2e-5) << "frame " << f;
    EXPECT_LE(mm, 0.5e-3 + 1e-9) << "frame " << f;
    EXPECT_EQ(d.row(3).cwiseAbs().maxCoeff(), 0.0) << "frame " << f;
  }
  EXPECT_EQ(decode_animation(*back).head_poses.size(), a.head_poses.size());
  // Without one, none comes back; a track of the wrong length is refused.
  Animation plain = a;
  plain.head_poses.clear();
  auto rp = encode_v1(plain, p);
  ASSERT_TRUE(rp.ok());
  auto bp = decode_v1(rp->bytes, "mem.3ba");
  ASSERT_TRUE(bp.ok());
  EXPECT_TRUE(bp->head_poses.empty());
  EXPECT_LT(rp->bytes.size(), r->bytes.size());
  // Predicted and range-coded: far below the 96 raw bytes a frame of the first layout.
  EXPECT_LT(r->bytes.size() - rp->bytes.size(), 16 * a.head_poses.size() + 40)
      << (r->bytes.size() - rp->bytes.size()) << " bytes for " << a.head_poses.size() << " poses";
  a.head_poses.pop_back();
  EXPECT_FALSE(encode_v1(a, p).ok());
}

TEST(CodecV1, KgBoundAndFixedComponents) {
  const Animation a = test::rank_k_animation(16, 30, 5);
  CodecV1Params p;
  p.kg_percent = 0.5;
  auto r = encode_v1(a, p);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_LE(r->error.kg_percent, 0.5);
  CodecV1Params q;
  q.components = 3;
  auto r3 = encode_v1(a, q);
  ASSERT_TRUE(r3.ok()) << r3.error().message;
  EXPECT_EQ(r3->components, 3);
}

TEST(CodecV1, EmbedsTexture) {
  Animation a = test::rank_k_animation(8, 10, 3);
  a.topology.material.texture_data = {0x89, 'P', 'N', 'G', 1, 2, 3, 4};
  CodecV1Params p;
  p.components = 3;
  auto r = encode_v1(a, p);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->decoded.topology.material.texture_data, a.topology.material.texture_data);
}

class HostileV1 : public ::testing::Test {
 protected:
  void SetUp() override {
    const Animation a = test::rank_k_animation(10, 12, 4);
    CodecV1Params p;
    p.components = 4;
    auto r = encode_v1(a, p);
    ASSERT_TRUE(r.ok());
    good = r->bytes;
  }
  void expect_error(const std::string& bytes, const std::string& what) {
    auto r = decode_v1(bytes, "h.3ba");
    ASSERT_FALSE(r.ok()) << what;
    EXPECT_NE(r.error().message.find("h.3ba: byte "), std::string::npos) << r.error().message;
  }
  // Rewrites a HEAD field and fixes the section's checksum, so only the size checks can catch it.
  std::string with_header_u32(size_t field_offset, uint32_t value) {
    std::string b = good;
    std::memcpy(b.data() + 12 + 28 + field_offset, &value, 4);
    return b;
  }
  std::string good;
};

TEST_F(HostileV1, TruncatedAnywhere) {
  for (size_t cut = 0; cut < good.size(); cut += std::max<size_t>(1, good.size() / 97)) {
    expect_error(good.substr(0, cut), "cut at " + std::to_string(cut));
  }
  expect_error(good.substr(0, good.size() - 1), "one byte short");
}

TEST_F(HostileV1, WrongMagicAndVersion) {
  std::string b = good;
  b[1] = 'X';
  expect_error(b, "magic");
  b = good;
  b[8] = 2;
  expect_error(b, "version");
}

TEST_F(HostileV1, BadChecksum) {
  for (size_t at : {size_t(12 + 28 + 1), good.size() / 2, good.size() - 40}) {
    std::string b = good;
    b[at] = char(b[at] ^ 0x5A);
    expect_error(b, "flipped byte " + std::to_string(at));
  }
}

TEST_F(HostileV1, OversizedCountsWithValidChecksums) {
  // Recompute the HEAD checksum after editing, like an attacker would.
  auto fix_crc = [](std::string b) {
    uint32_t c = 0xFFFFFFFFu;
    for (size_t i = 0; i < 36; ++i) {
      c ^= uint8_t(b[12 + 28 + i]);
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    }
    c ^= 0xFFFFFFFFu;
    std::memcpy(b.data() + 12 + 24, &c, 4);
    return b;
  };
  expect_error(fix_crc(with_header_u32(0, 0xFFFFFFFFu)), "frames");
  expect_error(fix_crc(with_header_u32(4, 1u << 24)), "vertices beyond the coded data");
  expect_error(fix_crc(with_header_u32(8, 4000)), "components");
  expect_error(fix_crc(with_header_u32(12, 1u << 25)), "triangles");
  expect_error(fix_crc(with_header_u32(16, 1u << 30)), "uvs");
  expect_error(good + "trailing", "trailing bytes");
}

TEST(CodecV1, IctSequenceMeetsTheTargets) {
  const std::string dir = test::shared_data("ict-facekit");
  if (!std::filesystem::exists(dir + "/ict_expressions_f32.bin")) GTEST_SKIP() << "no ICT FaceKit data in " << dir;
  IctSequenceParams sp;
#ifdef MESHREEL_SANITIZED
  // 240 frames take 70 s under the sanitizers: there the encoder runs on a quarter of the take and only the
  // error bound is checked (the size target needs the whole take; the Release run checks it).
  sp.frames = 60;
#endif
  auto a = make_ict_sequence(dir, sp);
  ASSERT_TRUE(a.ok()) << a.error().message;
  CodecV1Params p;
  p.max_error_mm = 0.5;
  auto r = encode_v1(*a, p);
  ASSERT_TRUE(r.ok()) << r.error().message;
  const double bpfv = 8.0 * double(r->bytes.size()) / double(a->num_frames() * a->num_vertices());
  const uint64_t legacy = legacy_3ba_size(a->num_frames(), a->num_vertices(), r->components, a->topology.F.rows(), a->topology.UV.rows());
  std::printf("ICT %d frames, max 0.5 mm: %d components, step %.4f mm, %zu bytes, %.3f bpfv, max %.4f mm, KG %.4f%%, "
              "%.2f s, %d trials, legacy at same n %.2fx, sizes: basis %llu coef %llu topo %llu uvs %llu\n",
              int(a->num_frames()), r->components, r->coefficient_step_mm, r->bytes.size(), bpfv, r->error.max_mm, r->error.kg_percent,
              r->seconds, r->trials, double(legacy) / double(r->bytes.size()), (unsigned long long)r->sizes.basis,
              (unsigned long long)r->sizes.coefficients, (unsigned long long)r->sizes.topology, (unsigned long long)r->sizes.uvs);
  EXPECT_LE(r->error.max_mm, 0.5);
#ifndef MESHREEL_SANITIZED
  EXPECT_LE(bpfv, 1.5);
#endif
}

}  // namespace
}  // namespace meshreel
