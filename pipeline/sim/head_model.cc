#include "pipeline/sim/head_model.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <utility>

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

}  // namespace

bool Identity::IsDefault() const {
  return face_width == 1 && face_length == 1 && nose == 1 && lip_thickness == 1 && jaw_width == 1;
}

bool Identity::IsValid(std::string* error) const {
  const std::pair<const char*, double> fields[] = {{"face_width", face_width},
                                                   {"face_length", face_length},
                                                   {"nose", nose},
                                                   {"lip_thickness", lip_thickness},
                                                   {"jaw_width", jaw_width}};
  for (const auto& [name, v] : fields)
    if (!(v >= 0.7 && v <= 1.4)) {
      *error = std::string("identity: ") + name + " = " + std::to_string(v) + ", expected a scale in [0.7, 1.4]";
      return false;
    }
  return true;
}

Expected<Identity> Identity::Parse(const std::string& spec) {
  if (spec == "B") return PersonB();
  Identity id;
  size_t start = 0;
  while (start < spec.size()) {
    size_t end = spec.find(',', start);
    if (end == std::string::npos) end = spec.size();
    const std::string item = spec.substr(start, end - start);
    start = end + 1;
    if (item.empty()) continue;
    const size_t eq = item.find('=');
    if (eq == std::string::npos)
      return Status::Error("identity: '" + item + "': expected NAME=SCALE (face_width, face_length, nose, "
                           "lip_thickness, jaw_width)");
    const std::string name = item.substr(0, eq), value = item.substr(eq + 1);
    char* rest = nullptr;
    const double v = std::strtod(value.c_str(), &rest);
    if (value.empty() || rest == nullptr || *rest != '\0')
      return Status::Error("identity: " + name + " = '" + value + "': expected a number");
    if (name == "face_width") id.face_width = v;
    else if (name == "face_length") id.face_length = v;
    else if (name == "nose") id.nose = v;
    else if (name == "lip_thickness") id.lip_thickness = v;
    else if (name == "jaw_width") id.jaw_width = v;
    else
      return Status::Error("identity: unknown field '" + name + "' (face_width, face_length, nose, lip_thickness, "
                           "jaw_width)");
  }
  std::string error;
  if (!id.IsValid(&error)) return Status::Error(error);
  return id;
}

Identity Identity::PersonB() {
  Identity b;
  b.face_width = 1.1;
  b.face_length = 0.92;
  b.nose = 1.25;
  b.lip_thickness = 1.3;
  b.jaw_width = 1.15;
  return b;
}

std::string Identity::ToString() const {
  char buf[160];
  std::snprintf(buf, sizeof buf, "face_width=%g,face_length=%g,nose=%g,lip_thickness=%g,jaw_width=%g", face_width,
                face_length, nose, lip_thickness, jaw_width);
  return buf;
}

// Lip opening profile across the mouth, 1 at the centre, 0 at the corners
// with zero slope there (C1), so the skin around the corners does not crease.
double HeadModel::Profile(double x) const {
  const double u = x / (g_.mouth_width / 2);
  const double v = std::max(0.0, 1 - u * u);
  return v * std::sqrt(v);
}

HeadModel::HeadModel(const Identity& identity) : identity_(identity) {
  const double w = identity.face_width, l = identity.face_length, nose = identity.nose,
               lip = identity.lip_thickness, jaw = identity.jaw_width * identity.face_width;
  g_.half_width = kHalfWidth * w;
  g_.half_height = kHalfHeight * l;
  g_.mouth_y = kMouthY * l;
  g_.mouth_width = kNeutralMouthWidth * w;
  g_.eye_x = 32 * w;
  g_.eye_y = -20 * l;
  g_.eye_half_width = 13 * w;
  g_.eye_half_height = 5.5 * l;
  g_.iris = 5;
  g_.lip_half_height = 7 * lip;
  g_.lip_fullness = 6 * lip;
  g_.nose_top = -35 * l;
  g_.nose_tip = 15 * l;
  g_.nose_end = 25 * l;
  g_.nose_height = 20 * nose;
  g_.nose_width = nose;
  g_.cheek_y = 25 * l;
  g_.chin_y = 88 * l;
  g_.chin_width = 15 * jaw;
  g_.jaw_inner = 45 * jaw;
  g_.jaw_outer = 70 * jaw;
  g_.jaw_reach = 25 * l;
  g_.upper_lift_reach = 6 * lip;
  g_.lip_weight_x = 22 * w;
  g_.lip_weight_y = 12 * lip;
  for (double x : {-40.0, -20.0, 0.0, 20.0, 40.0})
    for (double y : {-75.0, -55.0}) markers_.emplace_back(x, y);                        // forehead
  for (double y : {-15.0, -3.0, 8.0, 16.0}) markers_.emplace_back(0, y);               // nose ridge
  markers_.emplace_back(-11, 20);                                                        // nose wings
  markers_.emplace_back(11, 20);
  for (double c : {-32.0, 32.0}) {                                                       // around the eyes
    markers_.emplace_back(c - 18, -20);
    markers_.emplace_back(c + 18, -20);
    markers_.emplace_back(c, -20 - 12);
    markers_.emplace_back(c, -20 + 11);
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
  for (cv::Vec2d& m : markers_) m = {m[0] * w, m[1] * l};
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
  marker_cols_ = static_cast<int>(std::ceil(2 * g_.half_width / kMarkerCell));
  marker_rows_ = static_cast<int>(std::ceil(2 * g_.half_height / kMarkerCell));
  marker_cells_.resize(static_cast<size_t>(marker_cols_) * marker_rows_);
  for (int r = 0; r < marker_rows_; ++r)
    for (int c = 0; c < marker_cols_; ++c) {
      const double x0 = -g_.half_width + c * kMarkerCell, y0 = -g_.half_height + r * kMarkerCell;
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
  const int c = static_cast<int>(std::floor((X[0] + g_.half_width) / kMarkerCell));
  const int r = static_cast<int>(std::floor((X[1] + g_.half_height) / kMarkerCell));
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
    const double next = x - Displacement({xm, g_.mouth_y}, pose)[0];
    const bool done = std::abs(next - xm) < 1e-7;
    xm = next;
    if (done) break;
  }
  return xm;
}

double HeadModel::NeutralDepth(double x, double y) const {
  const double w = identity_.face_width, l = identity_.face_length;
  const double r2 = (x / g_.half_width) * (x / g_.half_width) + (y / g_.half_height) * (y / g_.half_height);
  if (r2 >= 0.97) return std::numeric_limits<double>::infinity();
  double z = kDepth * (1 - std::sqrt(1 - r2));
  // Nose: a ridge rising smoothly from the bridge (y = -35) to the tip
  // (y = 15, 20 mm high), then tucked under towards the upper lip.
  double h = 0;
  if (y > g_.nose_top && y <= g_.nose_tip)
    h = g_.nose_height * std::pow((y - g_.nose_top) / (g_.nose_tip - g_.nose_top), 1.5);
  else if (y > g_.nose_tip && y < g_.nose_end)
    h = g_.nose_height * (1 - (y - g_.nose_tip) / (g_.nose_end - g_.nose_tip)) *
        (1 - (y - g_.nose_tip) / (g_.nose_end - g_.nose_tip));
  if (h > 0) {
    const double sigma = (6 + 0.12 * (y + 25 * l)) * g_.nose_width;
    z -= h * std::exp(-(x * x) / (2 * sigma * sigma));
  }
  z += 7 * Gauss2(std::abs(x) - g_.eye_x, y - g_.eye_y, 13 * w, 8 * l);                 // eye sockets
  z -= 3 * Gauss2(std::abs(x) - 40 * w, y - g_.cheek_y, 15 * w, 15 * l);                 // cheeks
  z -= g_.lip_fullness * Gauss2(x, y - g_.mouth_y, 18 * w, g_.lip_half_height);          // lips
  z -= 5 * Gauss2(x, y - g_.chin_y, g_.chin_width, 10 * l);                              // chin
  return z;
}

double HeadModel::LipWeight(const cv::Vec2d& X) const {
  return Gauss2(X[0], X[1] - g_.mouth_y, g_.lip_weight_x, g_.lip_weight_y);
}

cv::Vec3d HeadModel::Displacement(const cv::Vec2d& X, const HeadPose& pose) const {
  const auto& a = pose.articulation;
  const double aperture = a.LipApertureMm();
  const double jaw_drop = 0.9 * a.jaw_open_mm;
  const double prof = Profile(X[0]);
  const double lips = LipWeight(X);
  double dy = 0, dz = 0;
  if (X[1] <= g_.mouth_y) {
    dy = -0.3 * aperture * prof * Gauss2(0, X[1] - g_.mouth_y, 1, g_.upper_lift_reach);  // the upper lip lifts
  } else {
    // Near the lips the lower lip follows the aperture; further down the
    // chin follows the jaw, which hinges at the sides of the face.
    const double t = Smoothstep(g_.mouth_y, g_.mouth_y + g_.jaw_reach, X[1]);
    const double jaw = jaw_drop * (1 - Smoothstep(g_.jaw_inner, g_.jaw_outer, std::abs(X[0])));
    dy = (1 - t) * 0.7 * aperture * prof + t * jaw;
    dz = 0.25 * t * jaw;  // the jaw rotates back as it opens
  }
  const double width = g_.mouth_width * (1 + 0.12 * a.lip_spread - 0.25 * a.lip_round);
  const double dx = (width / g_.mouth_width - 1) * X[0] * lips;
  dz -= 5 * a.lip_round * lips;  // rounding protrudes the lips
  return {dx, dy, dz};
}

MouthShape HeadModel::Mouth(const HeadPose& pose) const {
  const auto& a = pose.articulation;
  MouthShape m;
  m.width_mm = g_.mouth_width * (1 + 0.12 * a.lip_spread - 0.25 * a.lip_round);
  const double aperture = a.LipApertureMm();
  m.upper_margin_y = g_.mouth_y - 0.3 * aperture;
  m.lower_margin_y = g_.mouth_y + 0.7 * aperture;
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
    const double dx = 13.35 * identity_.face_width * std::abs(0.12 * a.lip_spread - 0.25 * a.lip_round) + 0.01;
    const double dy = std::max(0.7 * aperture, 0.9 * a.jaw_open_mm) + 0.01;
    const double ax = std::max(std::abs(x) - dx, 0.0) / g_.half_width, ay = std::max(std::abs(y) - dy, 0.0) / g_.half_height;
    if (ax * ax + ay * ay >= 0.97) return s;
  }
  const double y_upper = g_.mouth_y - 0.3 * aperture * Profile(xm);
  const double y_lower = g_.mouth_y + 0.7 * aperture * Profile(xm);
  if (std::abs(xm) < g_.mouth_width / 2 && y > y_upper && y < y_lower) {
    // Inside the open mouth: upper teeth fixed to the skull, lower teeth and
    // tongue carried by the jaw, dark cavity behind.
    const double jaw_drop = 0.9 * pose.articulation.jaw_open_mm;
    const double z_in = NeutralDepth(x, g_.mouth_y) + 4;
    s.hit = true;
    s.material_xy = {x, y};
    const double w = identity_.face_width;
    if (y < g_.mouth_y + 8 && std::abs(x) < 22 * w) {
      s.material = Material::kTeeth;
      s.z_mm = z_in + 1;
      s.albedo = 0.85;
    } else if (y > g_.mouth_y + jaw_drop - 8 && std::abs(x) < 20 * w) {
      s.material = Material::kTeeth;
      s.z_mm = z_in + 2 + 0.25 * jaw_drop;
      s.albedo = 0.8;
      s.material_xy = {x, y - jaw_drop};
    } else if (std::abs(x) < 18 * w) {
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
  const bool upper = y <= (std::abs(xm) < g_.mouth_width / 2 ? y_upper : g_.mouth_y);
  // Fixed-point iteration X = x - D(X): D varies slowly (|dD/dX| < 1), so it
  // contracts; stop when it moves less than a micrometre.
  cv::Vec2d X = guess ? *guess : cv::Vec2d(x, y);
  for (int k = 0; k < 50; ++k) {
    cv::Vec2d probe = X;
    probe[1] = upper ? std::min(probe[1], g_.mouth_y) : std::max(probe[1], g_.mouth_y + 1e-9);
    const cv::Vec3d d = Displacement(probe, pose);
    const cv::Vec2d next(x - d[0], y - d[1]);
    const double step = cv::norm(next - X);
    X = next;
    if (step < 1e-3) break;  // 1 micrometre
  }
  X[1] = upper ? std::min(X[1], g_.mouth_y) : std::max(X[1], g_.mouth_y + 1e-9);
  const double z0 = NeutralDepth(X[0], X[1]);
  if (!std::isfinite(z0)) return s;
  s.hit = true;
  s.z_mm = z0 + Displacement(X, pose)[2];
  s.material_xy = X;
  const double lip = (X[0] / (g_.mouth_width / 2)) * (X[0] / (g_.mouth_width / 2)) +
                     ((X[1] - g_.mouth_y) / g_.lip_half_height) * ((X[1] - g_.mouth_y) / g_.lip_half_height);
  s.material = lip < 1 ? Material::kLip : Material::kSkin;
  s.albedo = lip < 1 ? 0.42 : SkinAlbedo(X);
  // Eyes (they do not move with speech); the upper lid closes over them.
  const double ex = std::abs(x) - g_.eye_x;
  const double half_open = g_.eye_half_height * (1 - std::clamp(pose.blink, 0.0, 1.0));
  if (std::abs(ex) < g_.eye_half_width) {
    const double opening = half_open * std::sqrt(1 - (ex / g_.eye_half_width) * (ex / g_.eye_half_width));
    if (std::abs(y - g_.eye_y) < opening) {
      const bool iris = ex * ex + (y - g_.eye_y) * (y - g_.eye_y) < g_.iris * g_.iris;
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
