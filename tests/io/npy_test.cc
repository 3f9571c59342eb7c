// .npy arrays: the header NumPy expects (64-byte aligned dict with dtype,
// order and shape) and a byte-exact round trip; bad files get a clear error.
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "pipeline/io/npy.h"

namespace articula::io {
namespace {

namespace fs = std::filesystem;

TEST(Npy, HeaderAndRoundTrip) {
  cv::Mat2f xy(3, 4);
  for (int y = 0; y < 3; ++y)
    for (int x = 0; x < 4; ++x) xy(y, x) = cv::Vec2f(x + 0.25f, -y - 0.5f);
  auto bytes = EncodeNpy(xy);
  ASSERT_TRUE(bytes);
  EXPECT_EQ(bytes->compare(0, 8, std::string("\x93NUMPY\x01\x00", 8)), 0);
  const size_t len = static_cast<unsigned char>((*bytes)[8]) | (static_cast<unsigned char>((*bytes)[9]) << 8);
  EXPECT_EQ((10 + len) % 64, 0u);
  EXPECT_EQ(bytes->substr(10, len).rfind("{'descr': '<f4', 'fortran_order': False, 'shape': (3, 4, 2), }", 0), 0u);
  EXPECT_EQ((*bytes)[10 + len - 1], '\n');
  EXPECT_EQ(bytes->size(), 10 + len + 3 * 4 * 2 * 4);

  const fs::path dir = fs::temp_directory_path() / "articula_npy_test";
  fs::create_directories(dir);
  for (const cv::Mat& m : {cv::Mat(xy), cv::Mat(cv::Mat1b(5, 7, uint8_t{9})), cv::Mat(cv::Mat3b(2, 2, cv::Vec3b(1, 2, 3)))}) {
    const std::string path = (dir / "a.npy").string();
    ASSERT_TRUE(WriteNpy(m, path));
    auto back = ReadNpy(path);
    ASSERT_TRUE(back) << back.message();
    EXPECT_EQ(back->type(), m.type());
    EXPECT_EQ(back->size(), m.size());
    EXPECT_EQ(cv::norm(*back, m, cv::NORM_INF), 0.0);
  }
  std::ofstream(dir / "bad.npy") << "not numpy";
  auto bad = ReadNpy((dir / "bad.npy").string());
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.message().find("bad.npy: not a NumPy array file"), std::string::npos) << bad.message();
  EXPECT_FALSE(EncodeNpy(cv::Mat1i(2, 2, 0)));  // int32 is not written
}

}  // namespace
}  // namespace articula::io
