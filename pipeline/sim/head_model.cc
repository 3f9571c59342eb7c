#include "pipeline/sim/head_model.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace articula::sim {

namespace {

double Smoothstep(double a, double b, double v) {
  const double t = std::clamp((v - a) / (b - a), 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

double Gauss2(double dx, double dy, double sx, double sy) {
  const double e = -(dx * dx) / (2 * sx * sx) - (dy * dy) / (2 * sy * sy);
  // Beyond 9 sigma the bump is below 1e-17 of its height: 0, without exp.
  return e < -40 ? 0.0 : std::exp(e);
}

constexpr double kEyeX = 32, kEyeY = -20, kEyeHalfWidth = 13, kEyeHalfHeight = 5.5, kIrisRadius = 5;
constexpr double kLipHalfHeight = 7;

// Lip opening profile across the mouth, 1 at the centre, 0 at the corners
// with zero slope there (C1), so the skin around the corners does not crease.
double Profile(double x) {
  const double u = x / (HeadModel::kNeutralMouthWidth / 2);
  const double v = std::max(0.0, 1 - u * u);
  return v * std::sqrt(v);
}

}  // namespace

HeadModel::HeadModel() {
  for (double x : {-40.0, -20.0, 0.0, 20.0, 40.0})
    for (double y : {-75.0, -55.0}) markers_.emplace_back(x, y);                        // forehead
  for (double y : {-15.0, -3.0, 8.0, 16.0}) markers_.emplace_back(0, y);               // nose ridge
  markers_.emplace_back(-11, 20);                                                        // nose wings
  markers_.emplace_back(11, 20);
  for (double c : {-kEyeX, kEyeX}) {                                                     // around the eyes
    markers_.emplace_back(c - 18, kEyeY);
    markers_.emplace_back(c + 18, kEyeY);
    markers_.emplace_back(c, kEyeY - 12);
    markers_.emplace_back(c, kEyeY + 11);
  }
  for (double s : {-1.0, 1.0}) {                                                         // cheeks
    markers_.emplace_back(s * 45, 10);
    markers_.emplace_back(s * 50, 30);
    markers_.emplace_back(s * 38, 40);
    markers_.emplace_back(s * 55, 52);
  }
  for (double s : {-1.0, 1.0}) {                                                         // lips
    markers_.emplace_back(s * 10, 45);
    markers_.emplace_back(s * 20, 47);
    markers_.emplace_back(s * 10, 56);
    markers_.emplace_back(s * 20, 54);
    markers_.emplace_back(s * 28, 50);
  }
  markers_.emplace_back(0, 44);
  markers_.emplace_back(0, 57);
  markers_.emplace_back(0, 80);                                                          // chin
  markers_.emplace_back(-20, 78);
  markers_.emplace_back(20, 78);
  const size_t n = static_cast<size_t>(std::lround(2 * kTableHalf / kTableStep)) + 2;
  for (auto& t : tables_) t.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const double v = -kTableHalf + static_cast<double>(i) * kTableStep;
    tables_[0][i] = static_cast<float>(std::sin(0.31 * v));
    tables_[1][i] = static_cast<float>(std::sin(0.23 * v));
    tables_[2][i] = static_cast<float>(std::sin(1.7 * v));
    tables_[3][i] = static_cast<float>(std::cos(1.7 * v));
    tables_[4][i] = static_cast<float>(std::sin(2.1 * v));
    tables_[5][i] = static_cast<float>(std::cos(2.1 * v));
  }
  marker_cols_ = static_cast<int>(std::ceil(2 * kHalfWidth / kMarkerCell));
  marker_rows_ = static_cast<int>(std::ceil(2 * kHalfHeight / kMarkerCell));
  marker_cells_.resize(static_cast<size_t>(marker_cols_) * marker_rows_);
  for (int r = 0; r < marker_rows_; ++r)
    for (int c = 0; c < marker_cols_; ++c) {
      const double x0 = -kHalfWidth + c * kMarkerCell, y0 = -kHalfHeight + r * kMarkerCell;
      for (size_t i = 0; i < markers_.size(); ++i) {
        const double dx = std::max({x0 - markers_[i][0], 0.0, markers_[i][0] - (x0 + kMarkerCell)});
        const double dy = std::max({y0 - markers_[i][1], 0.0, markers_[i][1] - (y0 + kMarkerCell)});
        if (dx * dx + dy * dy < kMarkerRadius * kMarkerRadius) marker_cells_[r * marker_cols_ + c].push_back(static_cast<int>(i));
      }
    }
}

double HeadModel::Lookup(const std::vector<float>& t, double v) {
  const double f = std::clamp((v + kTableHalf) / kTableStep, 0.0, static_cast<double>(t.size() - 2));
  const size_t i = static_cast<size_t>(f);
  const double w = f - static_cast<double>(i);
  return t[i] + w * (t[i + 1] - t[i]);
}

// 0.55 (1 + 0.06 sin(0.31 x) sin(0.23 y) + 0.04 sin(1.7 x + 2.1 y)).
double HeadModel::SkinAlbedo(const cv::Vec2d& X) const {
  const double s12 = Lookup(tables_[2], X[0]) * Lookup(tables_[5], X[1]) + Lookup(tables_[3], X[0]) * Lookup(tables_[4], X[1]);
  return 0.55 * (1 + 0.06 * Lookup(tables_[0], X[0]) * Lookup(tables_[1], X[1]) + 0.04 * s12);
}

bool HeadModel::OnMarker(const cv::Vec2d& X) const {
  const int c = static_cast<int>(std::floor((X[0] + kHalfWidth) / kMarkerCell));
  const int r = static_cast<int>(std::floor((X[1] + kHalfHeight) / kMarkerCell));
  if (c < 0 || r < 0 || c >= marker_cols_ || r >= marker_rows_) return false;
  for (int i : marker_cells_[r * marker_cols_ + c]) {
    const cv::Vec2d d = markers_[i] - X;
    if (d.dot(d) < kMarkerRadius * kMarkerRadius) return true;
  }
  return false;
}

double HeadModel::MouthLineX(double x, const HeadPose& pose) const {
  double xm = x;
  for (int k = 0; k < 50; ++k) {
    const double next = x - Displacement({xm, kMouthY}, pose)[0];
    const bool done = std::abs(next - xm) < 1e-7;
    xm = next;
    if (done) break;
  }
  return xm;
}

double HeadModel::NeutralDepth(double x, double y) const {
  const double r2 = (x / kHalfWidth) * (x / kHalfWidth) + (y / kHalfHeight) * (y / kHalfHeight);
  if (r2 >= 0.97) return std::numeric_limits<double>::infinity();
  double z = kDepth * (1 - std::sqrt(1 - r2));
  // Nose: a ridge rising smoothly from the bridge (y = -35) to the tip
  // (y = 15, 20 mm high), then tucked under towards the upper lip.
  double h = 0;
  if (y > -35 && y <= 15) h = 20 * std::pow((y + 35) / 50, 1.5);
  else if (y > 15 && y < 25) h = 20 * (1 - (y - 15) / 10) * (1 - (y - 15) / 10);
  if (h > 0) {
    const double sigma = 6 + 0.12 * (y + 25);
    z -= h * std::exp(-(x * x) / (2 * sigma * sigma));
  }
  z += 7 * Gauss2(std::abs(x) - kEyeX, y - kEyeY, 13, 8);   // eye sockets
  z -= 3 * Gauss2(std::abs(x) - 40, y - 25, 15, 15);        // cheeks
  z -= 6 * Gauss2(x, y - kMouthY, 18, kLipHalfHeight);      // lips
  z -= 5 * Gauss2(x, y - 88, 15, 10);                       // chin
  return z;
}

double HeadModel::LipWeight(const cv::Vec2d& X) const { return Gauss2(X[0], X[1] - kMouthY, 22, 12); }

cv::Vec3d HeadModel::Displacement(const cv::Vec2d& X, const HeadPose& pose) const {
  const auto& a = pose.articulation;
  const double aperture = a.LipApertureMm();
  const double jaw_drop = 0.9 * a.jaw_open_mm;
  const double prof = Profile(X[0]);
  const double lips = LipWeight(X);
  double dy = 0, dz = 0;
  if (X[1] <= kMouthY) {
    dy = -0.3 * aperture * prof * Gauss2(0, X[1] - kMouthY, 1, 6);  // the upper lip lifts
  } else {
    // Near the lips the lower lip follows the aperture; further down the
    // chin follows the jaw, which hinges at the sides of the face.
    const double t = Smoothstep(kMouthY, kMouthY + 25, X[1]);
    const double jaw = jaw_drop * (1 - Smoothstep(45, 70, std::abs(X[0])));
    dy = (1 - t) * 0.7 * aperture * prof + t * jaw;
    dz = 0.25 * t * jaw;  // the jaw rotates back as it opens
  }
  const double width = kNeutralMouthWidth * (1 + 0.12 * a.lip_spread - 0.25 * a.lip_round);
  const double dx = (width / kNeutralMouthWidth - 1) * X[0] * lips;
  dz -= 5 * a.lip_round * lips;  // rounding protrudes the lips
  return {dx, dy, dz};
}

MouthShape HeadModel::Mouth(const HeadPose& pose) const {
  const auto& a = pose.articulation;
  MouthShape m;
  m.width_mm = kNeutralMouthWidth * (1 + 0.12 * a.lip_spread - 0.25 * a.lip_round);
  const double aperture = a.LipApertureMm();
  m.upper_margin_y = kMouthY - 0.3 * aperture;
  m.lower_margin_y = kMouthY + 0.7 * aperture;
  return m;
}

cv::Vec3d HeadModel::SkinToHead(const cv::Vec2d& X, const HeadPose& pose) const {
  const cv::Vec3d d = Displacement(X, pose);
  return {X[0] + d[0], X[1] + d[1], NeutralDepth(X[0], X[1]) + d[2]};
}

SurfacePoint HeadModel::At(double x, double y, const HeadPose& pose) const {
  return At(x, y, pose, MouthLineX(x, pose), nullptr);
}

SurfacePoint HeadModel::At(double x, double y, const HeadPose& pose, double xm, const cv::Vec2d* guess) const {
  SurfacePoint s;
  const double aperture = pose.articulation.LipApertureMm();
  // Off the face whatever the articulation: the skin moves by at most
  // |dx| <= |0.12 spread - 0.25 round| * max(X0 exp(-X0^2 / (2 22^2))) = 13.35 * that,
  // |dy| <= max(0.7 aperture, 0.9 jaw) (Displacement), so if no neutral
  // point within those of (x, y) is on the face (r^2 < 0.97), none is.
  {
    const auto& a = pose.articulation;
    const double dx = 13.35 * std::abs(0.12 * a.lip_spread - 0.25 * a.lip_round) + 0.01;
    const double dy = std::max(0.7 * aperture, 0.9 * a.jaw_open_mm) + 0.01;
    const double ax = std::max(std::abs(x) - dx, 0.0) / kHalfWidth, ay = std::max(std::abs(y) - dy, 0.0) / kHalfHeight;
    if (ax * ax + ay * ay >= 0.97) return s;
  }
  const double y_upper = kMouthY - 0.3 * aperture * Profile(xm);
  const double y_lower = kMouthY + 0.7 * aperture * Profile(xm);
  if (std::abs(xm) < kNeutralMouthWidth / 2 && y > y_upper && y < y_lower) {
    // Inside the open mouth: upper teeth fixed to the skull, lower teeth and
    // tongue carried by the jaw, dark cavity behind.
    const double jaw_drop = 0.9 * pose.articulation.jaw_open_mm;
    const double z_in = NeutralDepth(x, kMouthY) + 4;
    s.hit = true;
    s.material_xy = {x, y};
    if (y < kMouthY + 8 && std::abs(x) < 22) {
      s.material = Material::kTeeth;
      s.z_mm = z_in + 1;
      s.albedo = 0.85;
    } else if (y > kMouthY + jaw_drop - 8 && std::abs(x) < 20) {
      s.material = Material::kTeeth;
      s.z_mm = z_in + 2 + 0.25 * jaw_drop;
      s.albedo = 0.8;
      s.material_xy = {x, y - jaw_drop};
    } else if (std::abs(x) < 18) {
      s.material = Material::kTongue;
      s.z_mm = z_in + 14 - 6 * pose.articulation.tongue_up;
      s.albedo = 0.45;
      s.material_xy = {x, y - jaw_drop};
    } else {
      s.material = Material::kCavity;
      s.z_mm = z_in + 25;
      s.albedo = 0.06;
    }
    return s;
  }
  // Skin: invert spatial = X + D(X) on the branch this point belongs to.
  const bool upper = y <= (std::abs(xm) < kNeutralMouthWidth / 2 ? y_upper : kMouthY);
  // Fixed-point iteration X = x - D(X): D varies slowly (|dD/dX| < 1), so it
  // contracts; stop when it moves less than a micrometre.
  cv::Vec2d X = guess ? *guess : cv::Vec2d(x, y);
  for (int k = 0; k < 50; ++k) {
    cv::Vec2d probe = X;
    probe[1] = upper ? std::min(probe[1], kMouthY) : std::max(probe[1], kMouthY + 1e-9);
    const cv::Vec3d d = Displacement(probe, pose);
    const cv::Vec2d next(x - d[0], y - d[1]);
    const double step = cv::norm(next - X);
    X = next;
    if (step < 1e-3) break;  // 1 micrometre
  }
  X[1] = upper ? std::min(X[1], kMouthY) : std::max(X[1], kMouthY + 1e-9);
  const double z0 = NeutralDepth(X[0], X[1]);
  if (!std::isfinite(z0)) return s;
  s.hit = true;
  s.z_mm = z0 + Displacement(X, pose)[2];
  s.material_xy = X;
  const double lip = (X[0] / (kNeutralMouthWidth / 2)) * (X[0] / (kNeutralMouthWidth / 2)) +
                     ((X[1] - kMouthY) / kLipHalfHeight) * ((X[1] - kMouthY) / kLipHalfHeight);
  s.material = lip < 1 ? Material::kLip : Material::kSkin;
  s.albedo = lip < 1 ? 0.42 : SkinAlbedo(X);
  // Eyes (they do not move with speech); the upper lid closes over them.
  const double ex = std::abs(x) - kEyeX;
  const double half_open = kEyeHalfHeight * (1 - std::clamp(pose.blink, 0.0, 1.0));
  if (std::abs(ex) < kEyeHalfWidth) {
    const double opening = half_open * std::sqrt(1 - (ex / kEyeHalfWidth) * (ex / kEyeHalfWidth));
    if (std::abs(y - kEyeY) < opening) {
      const bool iris = ex * ex + (y - kEyeY) * (y - kEyeY) < kIrisRadius * kIrisRadius;
      s.material = iris ? Material::kIris : Material::kEye;
      s.albedo = iris ? 0.15 : 0.8;
      s.z_mm -= 2;  // the eyeball bulges out of the socket
      return s;
    }
  }
  if (OnMarker(X)) {
    s.material = Material::kMarker;
    s.albedo = 0.95;
  }
  return s;
}

}  // namespace articula::sim
