#include "pipeline/io/calibration_proto.h"

namespace articula::io {

namespace {

void PutMatx(const cv::Matx33d& m, google::protobuf::RepeatedField<double>* out) {
  for (int i = 0; i < 9; ++i) out->Add(m.val[i]);
}

Status GetMatx(const google::protobuf::RepeatedField<double>& in, const char* field, cv::Matx33d* m) {
  if (in.size() != 9)
    return Status::Error(std::string("calibration message: field '") + field + "' has " +
                         std::to_string(in.size()) + " values, expected 9 (3x3 row-major)");
  for (int i = 0; i < 9; ++i) m->val[i] = in[i];
  return Status::Ok();
}

}  // namespace

proto::Calibration CalibrationToProto(const Calibration& c) {
  proto::Calibration m;
  PutMatx(c.camera_matrix, m.mutable_camera_matrix());
  for (double k : c.camera_distortion) m.add_camera_distortion(k);
  PutMatx(c.projector_matrix, m.mutable_projector_matrix());
  for (double k : c.projector_distortion) m.add_projector_distortion(k);
  PutMatx(c.proj_from_cam_rotation, m.mutable_proj_from_cam_rotation());
  for (int i = 0; i < 3; ++i) m.add_proj_from_cam_translation_mm(c.proj_from_cam_translation_mm[i]);
  m.set_camera_width(c.camera_size.width);
  m.set_camera_height(c.camera_size.height);
  m.set_projector_width(c.projector_size.width);
  m.set_projector_height(c.projector_size.height);
  return m;
}

Expected<Calibration> CalibrationFromProto(const proto::Calibration& m) {
  Calibration c;
  Status s = GetMatx(m.camera_matrix(), "camera_matrix", &c.camera_matrix);
  if (s) s = GetMatx(m.projector_matrix(), "projector_matrix", &c.projector_matrix);
  if (s) s = GetMatx(m.proj_from_cam_rotation(), "proj_from_cam_rotation", &c.proj_from_cam_rotation);
  if (s && m.proj_from_cam_translation_mm_size() != 3)
    s = Status::Error("calibration message: field 'proj_from_cam_translation_mm' has " +
                      std::to_string(m.proj_from_cam_translation_mm_size()) + " values, expected 3");
  if (!s) return s;
  c.camera_distortion.assign(m.camera_distortion().begin(), m.camera_distortion().end());
  c.projector_distortion.assign(m.projector_distortion().begin(), m.projector_distortion().end());
  for (int i = 0; i < 3; ++i) c.proj_from_cam_translation_mm[i] = m.proj_from_cam_translation_mm(i);
  c.camera_size = cv::Size(static_cast<int>(m.camera_width()), static_cast<int>(m.camera_height()));
  c.projector_size = cv::Size(static_cast<int>(m.projector_width()), static_cast<int>(m.projector_height()));
  if (Status v = c.Validate(); !v) return Status::Error("calibration message: " + v.message());
  return c;
}

}  // namespace articula::io
