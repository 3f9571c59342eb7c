// Calibration::Validate catches what is not a camera-projector calibration.
#include <cmath>
#include <limits>
#include <string>

#include <gtest/gtest.h>

#include "pipeline/sim/default_rig.h"

namespace articula {
namespace {

TEST(Calibration, DefaultRigIsValid) {
  const Calibration c = sim::DefaultRigCalibration();
  EXPECT_TRUE(c.Validate()) << c.Validate().message();
  // The projector sits 250 mm to the right of the camera.
  const cv::Vec3d centre = c.ProjectorCentreInCam();
  EXPECT_NEAR(centre[0], 250.0, 1e-9);
  EXPECT_NEAR(centre[1], 0.0, 1e-9);
  EXPECT_NEAR(centre[2], 0.0, 1e-9);
}

TEST(Calibration, RotationMustBeARotation) {
  Calibration c = sim::DefaultRigCalibration();
  c.proj_from_cam_rotation = c.proj_from_cam_rotation * 1.01;
  Status s = c.Validate();
  ASSERT_FALSE(s);
  EXPECT_NE(s.message().find("Rp"), std::string::npos) << s.message();
  c = sim::DefaultRigCalibration();
  c.proj_from_cam_rotation = cv::Matx33d(1, 0, 0, 0, 1, 0, 0, 0, -1);  // a reflection
  EXPECT_FALSE(c.Validate());
}

TEST(Calibration, SizesIntrinsicsAndBaselineAreChecked) {
  Calibration c = sim::DefaultRigCalibration();
  c.camera_size = cv::Size(0, 480);
  EXPECT_NE(c.Validate().message().find("frameWidth"), std::string::npos);
  c = sim::DefaultRigCalibration();
  c.projector_matrix(0, 0) = -5;
  EXPECT_NE(c.Validate().message().find("Kp"), std::string::npos);
  c = sim::DefaultRigCalibration();
  c.camera_distortion = {0.1, 0.2, 0.3};
  EXPECT_NE(c.Validate().message().find("kc"), std::string::npos);
  c = sim::DefaultRigCalibration();
  c.proj_from_cam_translation_mm = cv::Vec3d(0, 0, 0);
  EXPECT_NE(c.Validate().message().find("Tp"), std::string::npos);
}

// The hostile tester's values, each accepted before and giving 0% valid
// frames (or a multi-gigabyte allocation): each now refused, naming the field.
TEST(Calibration, ValuesNoRigHasAreRefusedNamingTheField) {
  const double nan = std::nan(""), inf = std::numeric_limits<double>::infinity();
  const auto refused = [](Calibration c, const std::string& field, const std::string& what) {
    const Status s = c.Validate();
    EXPECT_FALSE(s) << what;
    EXPECT_NE(s.message().find(field), std::string::npos) << what << ": " << s.message();
  };
  Calibration c = sim::DefaultRigCalibration();
  for (const cv::Size size : {cv::Size(20000, 20000), cv::Size(10000, 10000), cv::Size(1, 1)}) {
    c = sim::DefaultRigCalibration();
    c.camera_size = size;
    refused(c, "frameWidth/frameHeight", "camera " + std::to_string(size.width));
    c = sim::DefaultRigCalibration();
    c.projector_size = size;
    refused(c, "screenResX/screenResY", "projector " + std::to_string(size.width));
  }
  c = sim::DefaultRigCalibration();
  c.projector_size = cv::Size(2147483647, 768);
  refused(c, "screenResX/screenResY", "a 2^31-1 projector");
  for (double f : {nan, inf, 1e308}) {
    c = sim::DefaultRigCalibration();
    c.camera_matrix(0, 0) = f;
    refused(c, "Kc", "fx " + std::to_string(f));
    c = sim::DefaultRigCalibration();
    c.projector_matrix(1, 1) = f;
    refused(c, "Kp", "fy " + std::to_string(f));
    c = sim::DefaultRigCalibration();
    c.camera_matrix(0, 2) = f;
    refused(c, "Kc", "cx " + std::to_string(f));
    c = sim::DefaultRigCalibration();
    c.camera_distortion = {f, 0, 0, 0, 0};
    refused(c, "kc", "k1 " + std::to_string(f));
    c = sim::DefaultRigCalibration();
    c.projector_distortion = {0, f, 0, 0, 0};
    refused(c, "kp", "projector k2 " + std::to_string(f));
    c = sim::DefaultRigCalibration();
    c.proj_from_cam_translation_mm[0] = f;
    refused(c, "Tp", "baseline " + std::to_string(f));
  }
}

}  // namespace
}  // namespace articula
