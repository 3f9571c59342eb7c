// Calibration::Validate catches what is not a camera-projector calibration.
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

}  // namespace
}  // namespace articula
