// The virtual rig's talking head as geometry: a face surface in head
// coordinates (mm; x right, y down, z depth away from the camera, origin on
// the face's front plane) that the articulation deforms, with materials,
// albedo and the skin's material coordinates (where a surface point sat on
// the neutral face: the true correspondence between frames).
//
// Built parametrically (not from scans): an ellipsoidal face 140 mm wide and
// 200 mm tall, a nose ridge, eye sockets with eyes and blinking lids, cheeks,
// lips 50 mm wide that open, close, round and spread, a jaw that carries the
// lower face, teeth and a tongue seen when the mouth opens, and about 50
// white painted markers on forehead, nose, around the eyes, cheeks and lips.
// The surface is a height field over (x, y): the camera looks at the face
// nearly head-on, so what it sees has one depth per direction.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "pipeline/core/status.h"
#include "pipeline/speech/coarticulation.h"

namespace articula::sim {

enum class Material : uint8_t { kNone = 0, kSkin, kLip, kMarker, kEye, kIris, kTeeth, kTongue, kCavity };

struct HeadPose {
  speech::Articulation articulation;
  double blink = 0;  // 0 open .. 1 closed
};

struct SurfacePoint {
  bool hit = false;
  double z_mm = 0;            // depth in head coordinates
  Material material = Material::kNone;
  double albedo = 0;          // 0..1
  cv::Vec2d material_xy;      // skin and lips: position on the neutral face (mm)
};

struct MouthShape {
  double width_mm = 0;        // corner to corner
  double upper_margin_y = 0;  // lip margins at x = 0 (y down)
  double lower_margin_y = 0;
  double aperture_mm() const { return lower_margin_y - upper_margin_y; }
};

// Who the head is: the parametric face's proportions, as scales of the
// rig's own person (all 1: person A, the constants below). Another
// identity is a second person B, whose neutral face can be exported as a
// mesh and articulated by the same phones (articulation transfer's proof);
// the rig renders only A (HeadHeightMap and HeadRenderer use the
// constants).
struct Identity {
  double face_width = 1;     // the face's x extent (and the mouth's width, the eyes' spacing)
  double face_length = 1;    // its y extent (and every feature's height on it)
  double nose = 1;           // the nose's height above the face and its width
  double lip_thickness = 1;  // the lips' height and fullness
  double jaw_width = 1;      // where the jaw hinges and the chin's width
  bool IsDefault() const;
  bool IsValid(std::string* error) const;  // each in [0.7, 1.4]
  // "face_width=1.1,nose=1.2" (unnamed fields stay 1), or "B" (PersonB);
  // errors name the field.
  static Expected<Identity> Parse(const std::string& spec);
  std::string ToString() const;
  // The second person of articulation transfer's proof: a wider, shorter
  // face, a bigger nose, fuller lips, a wider jaw (docs/VISEMES.md, "Transfer").
  static Identity PersonB();
};

class HeadModel {
 public:
  explicit HeadModel(const Identity& identity = {});
  const Identity& identity() const { return identity_; }
  // This identity's extents (the constants below for the default).
  double half_width() const { return g_.half_width; }
  double half_height() const { return g_.half_height; }
  double mouth_y() const { return g_.mouth_y; }
  double mouth_width() const { return g_.mouth_width; }
  // The neutral face's depth at material (x, y), head coordinates; infinite off the face.
  double NeutralDepthAt(double x, double y) const { return NeutralDepth(x, y); }

  SurfacePoint At(double x, double y, const HeadPose& pose) const;
  // The same for many samples: `mouth_line_x` is MouthLineX(x, pose) (it
  // depends on x only), `guess` a nearby sample's material coordinates that
  // start the inversion of the skin's displacement (or null).
  SurfacePoint At(double x, double y, const HeadPose& pose, double mouth_line_x, const cv::Vec2d* guess) const;
  // Material x of the mouth line at spatial x (spreading and rounding move it).
  double MouthLineX(double x, const HeadPose& pose) const;
  // Samples with y below this (above the nose tip) do not move with speech;
  // only the eyes' lids change there (with the blink).
  static constexpr double kStaticBelowY = -12;
  static constexpr double kEyeBandTop = -26, kEyeBandBottom = -14;
  MouthShape Mouth(const HeadPose& pose) const;
  // Where a point of the neutral face (material coordinates) is in this pose.
  cv::Vec3d SkinToHead(const cv::Vec2d& material_xy, const HeadPose& pose) const;
  const std::vector<cv::Vec2d>& markers() const { return markers_; }  // material coordinates

  static constexpr double kHalfWidth = 70, kHalfHeight = 100, kDepth = 90;
  static constexpr double kMouthY = 50, kNeutralMouthWidth = 50, kMarkerRadius = 1.5;

 private:
  // The identity's geometry (mm, head coordinates).
  struct Geometry {
    double half_width, half_height, mouth_y, mouth_width, eye_x, eye_y, eye_half_width, eye_half_height, iris;
    double lip_half_height, lip_fullness, nose_top, nose_tip, nose_end, nose_height, nose_width, cheek_y, chin_y,
        chin_width, jaw_inner, jaw_outer, jaw_reach, upper_lift_reach, lip_weight_x, lip_weight_y;
  };
  Identity identity_;
  Geometry g_;
  double Profile(double x) const;
  double NeutralDepth(double x, double y) const;
  cv::Vec3d Displacement(const cv::Vec2d& X, const HeadPose& pose) const;
  double LipWeight(const cv::Vec2d& X) const;
  bool OnMarker(const cv::Vec2d& X) const;
  double SkinAlbedo(const cv::Vec2d& X) const;
  // The skin's albedo pattern is separable into sines and cosines of x and
  // y (sin(a + b) = sin a cos b + cos a sin b), tabulated every 0.01 mm and
  // interpolated linearly (error ~(k h)^2 / 8 < 1e-4 of a term).
  static constexpr double kTableStep = 0.01, kTableHalf = 120;
  std::vector<float> tables_[6];  // sin .31x, sin .23y, sin 1.7x, cos 1.7x, sin 2.1y, cos 2.1y
  static double Lookup(const std::vector<float>& t, double v);
  std::vector<cv::Vec2d> markers_;
  // Markers by 8 mm cell of material coordinates (each cell lists the
  // markers within a radius of it), for OnMarker.
  static constexpr double kMarkerCell = 8;
  int marker_cols_ = 0, marker_rows_ = 0;
  std::vector<std::vector<int>> marker_cells_;
};

}  // namespace articula::sim
