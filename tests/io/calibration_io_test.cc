// Calibration files: SLStudio's XML reads as it is, XML and YAML round trip,
// and every broken file gets an error naming the file and the field.
#include <fstream>
#include <regex>

#include <gtest/gtest.h>

#include "pipeline/io/calibration_io.h"
#include "pipeline/io/calibration_proto.h"
#include "pipeline/sim/default_rig.h"
#include "tests/support/test_data.h"

namespace articula::io {
namespace {

namespace fs = std::filesystem;

// The SLStudio calibration's text, edited by the test to break one thing.
const char* kSlstudioLike = R"(<?xml version="1.0"?>
<opencv_storage>
<Kc type_id="opencv-matrix"><rows>3</rows><cols>3</cols><dt>f</dt>
  <data>2.19512036e+03 0. 8.43500000e+02 0. 2.19512036e+03 6.75500000e+02 0. 0. 1.</data></Kc>
<kc type_id="opencv-matrix"><rows>5</rows><cols>1</cols><dt>f</dt><data>-5.80352657e-02 0. 0. 0. 0.</data></kc>
<Kp type_id="opencv-matrix"><rows>3</rows><cols>3</cols><dt>f</dt>
  <data>2.60152563e+03 0. 8.66541504e+02 0. 2.60152563e+03 1.10911121e+03 0. 0. 1.</data></Kp>
<kp type_id="opencv-matrix"><rows>5</rows><cols>1</cols><dt>f</dt><data>-3.14900056e-02 0. 0. 0. 0.</data></kp>
<Rp type_id="opencv-matrix"><rows>3</rows><cols>3</cols><dt>f</dt>
  <data>9.64402318e-01 -1.20346159e-01 2.35467508e-01 1.53437316e-01 9.79882836e-01 -1.27619177e-01 -2.15372086e-01 1.59205735e-01 9.63466883e-01</data></Rp>
<Tp type_id="opencv-matrix"><rows>3</rows><cols>1</cols><dt>f</dt><data>-1.45282562e+02 -3.64983406e+01 6.79231644e+01</data></Tp>
<frameWidth>1688</frameWidth>
<frameHeight>1352</frameHeight>
<screenResX>1824</screenResX>
<screenResY>1140</screenResY>
</opencv_storage>
)";

std::string Write(const fs::path& dir, const std::string& name, const std::string& text) {
  const fs::path p = dir / name;
  std::ofstream(p) << text;
  return p.string();
}

TEST(CalibrationIo, ReadsTheSharedSlstudioFile) {
  ARTICULA_REQUIRE_SLSTUDIO();
  auto c = ReadCalibration((::articula::testing::SlstudioDir() / "calibration.xml").string());
  ASSERT_TRUE(c) << c.message();
  EXPECT_NEAR(c->camera_matrix(0, 0), 2195.12036, 1e-3);
  EXPECT_NEAR(c->camera_matrix(1, 2), 675.5, 1e-9);
  EXPECT_NEAR(c->camera_distortion[0], -0.0580352657, 1e-9);
  EXPECT_NEAR(c->projector_matrix(1, 2), 1109.11121, 1e-3);
  EXPECT_NEAR(c->proj_from_cam_translation_mm[0], -145.282562, 1e-4);
  EXPECT_EQ(c->camera_size, cv::Size(1688, 1352));
  EXPECT_EQ(c->projector_size, cv::Size(1824, 1140));
  // Baseline of this scanner: |centre| about 165 mm.
  EXPECT_NEAR(cv::norm(c->ProjectorCentreInCam()), 165.0, 5.0);
}

TEST(CalibrationIo, XmlAndYamlRoundTrip) {
  const fs::path dir = ::articula::testing::TempDir("calib_roundtrip");
  const Calibration c = sim::DistortedRigCalibration();
  for (const char* ext : {".xml", ".yml", ".yaml"}) {
    const std::string p = (dir / (std::string("rig") + ext)).string();
    ASSERT_TRUE(WriteCalibration(c, p)) << ext;
    auto back = ReadCalibration(p);
    ASSERT_TRUE(back) << back.message();
    EXPECT_LT(cv::norm(back->camera_matrix - c.camera_matrix), 1e-12);
    EXPECT_LT(cv::norm(back->proj_from_cam_rotation - c.proj_from_cam_rotation), 1e-12);
    EXPECT_LT(cv::norm(back->proj_from_cam_translation_mm - c.proj_from_cam_translation_mm), 1e-12);
    EXPECT_EQ(back->camera_distortion, c.camera_distortion);
    EXPECT_EQ(back->projector_size, c.projector_size);
  }
  EXPECT_FALSE(WriteCalibration(c, (dir / "rig.json").string()));
}

TEST(CalibrationIo, ProtoRoundTrip) {
  const Calibration c = sim::DistortedRigCalibration();
  auto back = CalibrationFromProto(CalibrationToProto(c));
  ASSERT_TRUE(back) << back.message();
  EXPECT_LT(cv::norm(back->proj_from_cam_rotation - c.proj_from_cam_rotation), 1e-15);
  EXPECT_EQ(back->camera_distortion, c.camera_distortion);
  proto::Calibration m = CalibrationToProto(c);
  m.mutable_camera_matrix()->RemoveLast();
  auto bad = CalibrationFromProto(m);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.message().find("camera_matrix"), std::string::npos) << bad.message();
}

struct Broken {
  const char* name;
  std::string from, to;   // edit applied to kSlstudioLike
  std::string expected;   // substring of the error
};

void PrintTo(const Broken& b, std::ostream* os) { *os << b.name; }

class CalibrationErrors : public ::testing::TestWithParam<Broken> {};

TEST_P(CalibrationErrors, NameTheFieldAndWhatWasExpected) {
  const Broken& b = GetParam();
  std::string text = kSlstudioLike;
  const size_t at = text.find(b.from);
  ASSERT_NE(at, std::string::npos) << b.from;
  text.replace(at, b.from.size(), b.to);
  if (std::string(b.name) == "missing_field") text.replace(text.find("</Kp>"), 5, "</Kq>");
  const fs::path dir = ::articula::testing::TempDir(std::string("calib_") + b.name);
  const std::string path = Write(dir, "calibration.xml", text);
  auto c = ReadCalibration(path);
  ASSERT_FALSE(c);
  EXPECT_NE(c.message().find(path), std::string::npos) << c.message();
  EXPECT_NE(c.message().find(b.expected), std::string::npos) << c.message();
}

INSTANTIATE_TEST_SUITE_P(
    Cases, CalibrationErrors,
    ::testing::Values(
        Broken{"missing_field", "<Kp type_id", "<Kq type_id", "missing field 'Kp'"},  // closing tag fixed below
        Broken{"wrong_size", "<rows>3</rows><cols>3</cols><dt>f</dt>\n  <data>2.19512036e+03 0. 8.43500000e+02 0. 2.19512036e+03 6.75500000e+02 0. 0. 1.</data>",
               "<rows>2</rows><cols>3</cols><dt>f</dt>\n  <data>2.19512036e+03 0. 8.43500000e+02 0. 2.19512036e+03 6.75500000e+02</data>",
               "'Kc' is 2x3, expected 3x3"},
        Broken{"not_rotation", "9.64402318e-01 -1.20346159e-01", "1.96440232e+00 -1.20346159e-01",
               "expected a rotation matrix"},
        Broken{"translation_size", "<data>-1.45282562e+02 -3.64983406e+01 6.79231644e+01</data>",
               "<data>-1.45282562e+02 -3.64983406e+01 6.79231644e+01 1.0</data>", "'Tp'"},
        Broken{"zero_width", "<frameWidth>1688</frameWidth>", "<frameWidth>0</frameWidth>",
               "'frameWidth' is 0.000000, expected a positive integer"},
        Broken{"text_width", "<frameWidth>1688</frameWidth>", "<frameWidth>wide</frameWidth>", "'frameWidth'"},
        Broken{"distortion_length", "<rows>5</rows><cols>1</cols><dt>f</dt><data>-5.80352657e-02 0. 0. 0. 0.</data>",
               "<rows>3</rows><cols>1</cols><dt>f</dt><data>-5.80352657e-02 0. 0.</data>", "'kc' has 3 coefficients"},
        Broken{"garbage", "<opencv_storage>", "<opencv_storage><<<not xml", "not valid XML"}),
    [](const auto& info) { return std::string(info.param.name); });

TEST(CalibrationIo, MissingAndEmptyFiles) {
  const fs::path dir = ::articula::testing::TempDir("calib_missing");
  auto c = ReadCalibration((dir / "nope.xml").string());
  ASSERT_FALSE(c);
  EXPECT_NE(c.message().find("not found"), std::string::npos) << c.message();
  c = ReadCalibration(Write(dir, "empty.xml", ""));
  ASSERT_FALSE(c);
}

}  // namespace
}  // namespace articula::io
