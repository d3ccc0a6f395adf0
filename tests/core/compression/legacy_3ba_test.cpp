#include "meshreel/legacy_3ba.h"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "compression/synthetic.h"
#include "meshreel/io/atomic_file.h"

namespace meshreel {
namespace {

namespace fs = std::filesystem;

std::string tmp(const std::string& name) { return (fs::temp_directory_path() / ("meshreel_legacy_" + name)).string(); }

CompressedAnimation sample(int n = 4) {
  const Animation a = test::rank_k_animation(6, 10, 4);
  PcaParams p;
  p.components = n;
  auto r = pca_compress(a, p);
  EXPECT_TRUE(r.ok());
  return make_compressed(a, r->pca);
}

TEST(Legacy3ba, RoundTripIsBitExact) {
  const CompressedAnimation c = sample();
  const std::string path = tmp("rt.3ba");
  ASSERT_TRUE(write_legacy_3ba(path, c).ok());
  EXPECT_EQ(fs::file_size(path), legacy_3ba_size(10, 49, 4, c.topology.F.rows(), c.topology.UV.rows()));
  auto back = read_legacy_3ba(path);
  ASSERT_TRUE(back.ok()) << back.error().message;
  auto same = [](const auto& a, const auto& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), sizeof(*a.data()) * size_t(a.size())) == 0;
  };
  EXPECT_TRUE(same(back->pca.mean, c.pca.mean));
  EXPECT_TRUE(same(back->pca.basis, c.pca.basis));
  EXPECT_TRUE(same(back->pca.coeffs, c.pca.coeffs));
  EXPECT_EQ(back->topology.F, c.topology.F);
  EXPECT_EQ(back->topology.FUV, c.topology.FUV);
  EXPECT_TRUE(same(back->topology.UV, c.topology.UV));
  // Writing what was read gives the same bytes.
  const std::string path2 = tmp("rt2.3ba");
  ASSERT_TRUE(write_legacy_3ba(path2, *back).ok());
  EXPECT_EQ(*read_file_bytes(path), *read_file_bytes(path2));
}

TEST(Legacy3ba, WithoutUvs) {
  CompressedAnimation c = sample();
  c.topology.UV.resize(0, 2);
  c.topology.FUV.resize(0, 3);
  const std::string path = tmp("nouv.3ba");
  ASSERT_TRUE(write_legacy_3ba(path, c).ok());
  auto back = read_legacy_3ba(path);
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_FALSE(back->topology.has_uvs());
  EXPECT_EQ(back->topology.F, c.topology.F);
}

TEST(Legacy3ba, HostileFilesAreAnsweredByErrors) {
  const CompressedAnimation c = sample();
  const std::string path = tmp("h.3ba");
  ASSERT_TRUE(write_legacy_3ba(path, c).ok());
  const std::string good = *read_file_bytes(path);
  auto expect_error = [&](std::string bytes, const std::string& what) {
    auto r = parse_legacy_3ba(bytes, "x.3ba");
    ASSERT_FALSE(r.ok()) << what;
    EXPECT_NE(r.error().message.find("x.3ba"), std::string::npos) << r.error().message;
  };
  for (size_t cut : {size_t(0), size_t(3), size_t(50), good.size() / 2, good.size() - 1}) {
    expect_error(good.substr(0, cut), "truncated at " + std::to_string(cut));
  }
  std::string huge = good;
  const int32_t big = 0x7ffffff0 / 3 * 3;
  std::memcpy(huge.data(), &big, 4);
  expect_error(huge, "huge L");
  std::string bad_cols = good;
  const int32_t L = c.pca.mean.size();
  const int32_t cols = 1 << 30;
  std::memcpy(bad_cols.data() + 4 + 4 * size_t(L) + 4, &cols, 4);
  expect_error(bad_cols, "huge basis columns");
  std::string bad_index = good;
  const size_t tri = 4 + 4 * size_t(L) + 8 + 4 * size_t(c.pca.basis.size()) + 8 + 4 * size_t(c.pca.coeffs.size()) + 4;
  const int32_t v = 1000000;
  std::memcpy(bad_index.data() + tri, &v, 4);
  expect_error(bad_index, "vertex index out of range");
  expect_error(good + "xx", "trailing bytes");
  EXPECT_FALSE(read_legacy_3ba(tmp("does-not-exist.3ba")).ok());
}

}  // namespace
}  // namespace meshreel
