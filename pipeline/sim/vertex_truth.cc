#include "pipeline/sim/vertex_truth.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include <tbb/parallel_for.h>

#include "pipeline/sim/rig_simulator.h"

namespace articula::sim {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Neighbouring pixels more than this apart in material coordinates are not
// one surface (the lips' margins, an occluding flank): a pixel is ~0.45 mm
// on the face and the skin stretches by well under a factor 3.
constexpr double kMaxPixelSpreadMm = 1.5;
// Newton on the line: converged when the material point is this close to
// the line (mm); it moves at most this far from the truth's guess (the
// guess is within ~0.4 mm, plus the vertex's offset times the angle between
// its line and the camera ray, the stretch of the skin on top).
constexpr double kSettledMm = 1e-4, kMaxRefineMoveMm = 10;
// HeadModel::At inverts the skin's displacement to 1e-3 mm: the point it
// finds there must be the material point itself.
constexpr double kSeenMm = 0.01;

bool IsSkin(Material m) { return m == Material::kSkin || m == Material::kLip || m == Material::kMarker; }

bool Finite(const cv::Vec2f& v) { return std::isfinite(v[0]) && std::isfinite(v[1]); }

enum class Sampled { kOffImage, kOffSkin, kOk };

// The truth's material coordinates at sub-pixel (u, v): bilinear over the
// four neighbours when all are skin and agree, else the nearest skin pixel
// within one pixel.
Sampled SampleMaterial(const cv::Mat& xy, double u, double v, cv::Vec2d* out) {
  if (!(u >= -0.5 && v >= -0.5 && u <= xy.cols - 0.5 && v <= xy.rows - 0.5)) return Sampled::kOffImage;
  const int c0 = static_cast<int>(std::floor(u)), r0 = static_cast<int>(std::floor(v));
  const double fu = u - c0, fv = v - r0;
  if (c0 >= 0 && r0 >= 0 && c0 + 1 < xy.cols && r0 + 1 < xy.rows) {
    const cv::Vec2f a = xy.at<cv::Vec2f>(r0, c0), b = xy.at<cv::Vec2f>(r0, c0 + 1);
    const cv::Vec2f c = xy.at<cv::Vec2f>(r0 + 1, c0), d = xy.at<cv::Vec2f>(r0 + 1, c0 + 1);
    bool ok = Finite(a) && Finite(b) && Finite(c) && Finite(d);
    if (ok)
      for (const cv::Vec2f& q : {b, c, d}) ok = ok && cv::norm(q - a) <= kMaxPixelSpreadMm;
    if (ok) {
      for (int i = 0; i < 2; ++i)
        (*out)[i] = (1 - fv) * ((1 - fu) * a[i] + fu * b[i]) + fv * ((1 - fu) * c[i] + fu * d[i]);
      return Sampled::kOk;
    }
  }
  const int cr = static_cast<int>(std::lround(u)), rr = static_cast<int>(std::lround(v));
  double best = 1.0 + 1e-9;  // one pixel
  bool found = false;
  for (int r = rr - 1; r <= rr + 1; ++r)
    for (int c = cr - 1; c <= cr + 1; ++c) {
      if (r < 0 || c < 0 || r >= xy.rows || c >= xy.cols) continue;
      const cv::Vec2f q = xy.at<cv::Vec2f>(r, c);
      const double dist = std::hypot(c - u, r - v);
      if (!Finite(q) || dist > best) continue;
      best = dist;
      *out = cv::Vec2d(q[0], q[1]);
      found = true;
    }
  return found ? Sampled::kOk : Sampled::kOffSkin;
}

// The truth's surface along the camera ray through p: its distance there
// (mm), bilinear over the four pixels around p's projection (linear in
// each point, so across an occluding edge it is nearer than the far side:
// such a point counts as hidden, as a measured vertex there is ambiguous).
// *patch: the four are one patch of skin (their material coordinates
// agree), where the interpolation is the surface's to micrometres.
double TruthAlongRay(const cv::Mat& points, const cv::Mat& xy, const cv::Matx33d& k, const cv::Vec3d& p, bool* patch) {
  *patch = false;
  const double u = (k(0, 0) * p[0] + k(0, 1) * p[1]) / p[2] + k(0, 2), v = k(1, 1) * p[1] / p[2] + k(1, 2);
  const int c0 = static_cast<int>(std::floor(u)), r0 = static_cast<int>(std::floor(v));
  if (!(c0 >= 0 && r0 >= 0 && c0 + 1 < points.cols && r0 + 1 < points.rows)) return kNaN;
  const cv::Vec3d ray = p / cv::norm(p);
  const double fu = u - c0, fv = v - r0;
  double along = 0;
  bool skin = true;
  const cv::Vec2f first = xy.at<cv::Vec2f>(r0, c0);
  for (int j = 0; j < 2; ++j)
    for (int i = 0; i < 2; ++i) {
      along += (i ? fu : 1 - fu) * (j ? fv : 1 - fv) * cv::Vec3d(points.at<cv::Vec3f>(r0 + j, c0 + i)).dot(ray);
      const cv::Vec2f m = xy.at<cv::Vec2f>(r0 + j, c0 + i);
      skin = skin && Finite(m) && cv::norm(m - first) <= kMaxPixelSpreadMm;
    }
  *patch = skin && std::isfinite(along);
  return along;
}

// The lips' two branches of the skin's displacement (HeadModel::At): a
// material point above the mouth line moves with the upper lip.
cv::Vec2d OnBranch(cv::Vec2d m, bool upper) {
  m[1] = upper ? std::min(m[1], HeadModel::kMouthY) : std::max(m[1], HeadModel::kMouthY + 1e-9);
  return m;
}

struct Line {
  cv::Vec3d origin, direction, e1, e2;  // e1, e2: orthonormal, across the line
};

Line MakeLine(const cv::Vec3d& origin, const cv::Vec3d& direction) {
  Line l;
  l.origin = origin;
  l.direction = direction;
  const cv::Vec3d other = std::abs(direction[0]) < 0.9 ? cv::Vec3d(1, 0, 0) : cv::Vec3d(0, 1, 0);
  l.e1 = cv::normalize(direction.cross(other));
  l.e2 = direction.cross(l.e1);
  return l;
}

struct Refined {
  bool settled = false;
  cv::Vec2d material;
  cv::Vec3d point;  // reference camera frame
};

// Newton on the material point until its position at the reference pose
// lies on the line (central differences: the model is smooth but for the
// nose tip's crease and the lips' branches; a step that does not reduce
// the miss is halved).
Refined RefineOnLine(const HeadModel& head, const ScenePose& pose, const Line& line, const cv::Vec2d& start, bool upper) {
  const auto point = [&](const cv::Vec2d& m) {
    return pose.cam_from_head_rotation * head.SkinToHead(m, pose.head) + pose.cam_from_head_translation_mm;
  };
  const auto miss = [&](const cv::Vec2d& m, cv::Vec3d* p) {
    *p = point(m);
    const cv::Vec3d d = *p - line.origin;
    return cv::Vec2d(d.dot(line.e1), d.dot(line.e2));
  };
  Refined out;
  cv::Vec2d m = OnBranch(start, upper);
  cv::Vec3d p;
  cv::Vec2d r = miss(m, &p);
  constexpr double h = 1e-4;
  for (int k = 0; k < 15 && cv::norm(r) >= kSettledMm * 0.01; ++k) {
    cv::Vec2d col[2];
    for (int a = 0; a < 2; ++a) {
      cv::Vec2d lo = m, hi = m;
      lo[a] -= h;
      hi[a] += h;
      // Differences stay on the point's branch of the lips.
      if (a == 1 && upper && hi[1] > HeadModel::kMouthY) hi = m;
      if (a == 1 && !upper && lo[1] <= HeadModel::kMouthY) lo = m;
      cv::Vec3d unused;
      col[a] = (miss(hi, &unused) - miss(lo, &unused)) / (hi[a] - lo[a]);
    }
    const cv::Matx22d j(col[0][0], col[1][0], col[0][1], col[1][1]);
    const double det = cv::determinant(j);
    if (!(std::abs(det) > 1e-12)) break;
    const cv::Vec2d step = -(j.inv() * r);
    double lambda = 1;
    bool better = false;
    for (int b = 0; b < 8; ++b, lambda *= 0.5) {
      const cv::Vec2d next = OnBranch(m + lambda * step, upper);
      cv::Vec3d pn;
      const cv::Vec2d rn = miss(next, &pn);
      if (cv::norm(rn) < cv::norm(r)) {
        m = next;
        p = pn;
        r = rn;
        better = true;
        break;
      }
    }
    if (!better) break;
    if (cv::norm(m - start) > kMaxRefineMoveMm) return out;
  }
  out.settled = cv::norm(r) < kSettledMm;
  out.material = m;
  out.point = p;
  return out;
}

// Whether the material point is the skin the head shows at its place at
// the reference pose (not under an eye, not inside the mouth).
bool SeenOnSkin(const HeadModel& head, const HeadPose& pose, const cv::Vec2d& m) {
  const cv::Vec3d h = head.SkinToHead(m, pose);
  const SurfacePoint s = head.At(h[0], h[1], pose);
  return s.hit && IsSkin(s.material) && cv::norm(s.material_xy - m) < kSeenMm;
}

double Median(std::vector<double> v) {
  if (v.empty()) return kNaN;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

enum class Outcome : uint8_t { kKnown, kOffImage, kOffSkin, kUnsettled, kTooFar, kHidden };

}  // namespace

bool VertexTruthOptions::IsValid(std::string* error) const {
  if (!(max_offset_mm > 0 && std::isfinite(max_offset_mm))) {
    *error = "VertexTruthOptions.max_offset_mm must be a positive length (mm), got " + std::to_string(max_offset_mm);
    return false;
  }
  if (!(max_median_truth_mm > 0 && std::isfinite(max_median_truth_mm))) {
    *error = "VertexTruthOptions.max_median_truth_mm must be a positive length (mm), got " +
             std::to_string(max_median_truth_mm);
    return false;
  }
  return true;
}

ReferenceFrameTruth ReferenceFrameTruth::FromGroup(const GroupTruth& truth, const cv::Matx33d& camera_matrix) {
  ReferenceFrameTruth r;
  r.surface_xy = truth.truth.surface_xy;
  r.points_mm = truth.truth.truth.points_mm;
  r.camera_matrix = camera_matrix;
  r.pose = truth.pose;
  return r;
}

std::string VertexTruthSummary::Describe() const {
  char s[320];
  std::snprintf(s, sizeof s,
                "%zu vertices: %zu with material coordinates, %zu off the image, %zu off the skin, %zu unsettled, "
                "%zu too far from the surface, %zu hidden; median offset %.4f mm, model against truth %.4f mm",
                vertices, known, off_image, off_skin, unsettled, too_far, hidden, median_offset_mm, median_truth_mm);
  return s;
}

Expected<VertexTruth> VertexTruth::Create(const HeadModel& head, const ReferenceFrameTruth& reference,
                                          const std::vector<cv::Vec3f>& vertices,
                                          const std::vector<cv::Vec3f>& directions,
                                          const VertexTruthOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) return Status::Error(error);
  const cv::Mat& xy = reference.surface_xy;
  const cv::Mat& points = reference.points_mm;
  if (xy.empty() || xy.type() != CV_32FC2)
    return Status::Error("reference truth surface_xy: expected a non-empty float32 H x W x 2 array (CV_32FC2)");
  if (points.type() != CV_32FC3 || points.size() != xy.size())
    return Status::Error("reference truth points_mm: expected a float32 H x W x 3 array (CV_32FC3) of surface_xy's size " +
                         std::to_string(xy.cols) + "x" + std::to_string(xy.rows));
  if (!directions.empty() && directions.size() != vertices.size())
    return Status::Error("vertex directions: expected none or one per vertex (" + std::to_string(vertices.size()) +
                         "), got " + std::to_string(directions.size()));
  const cv::Matx33d& k = reference.camera_matrix;
  if (!(k(0, 0) > 0 && k(1, 1) > 0 && k(2, 2) == 1))
    return Status::Error("reference truth camera_matrix: expected a pinhole matrix (fx, fy > 0, last row 0 0 1)");

  VertexTruth t;
  t.ref_rotation_ = reference.pose.cam_from_head_rotation;
  t.ref_translation_mm_ = reference.pose.cam_from_head_translation_mm;
  const size_t n = vertices.size();
  t.material_.assign(n, cv::Vec2d(kNaN, kNaN));
  t.offset_mm_.assign(n, std::numeric_limits<float>::quiet_NaN());
  std::vector<Outcome> outcome(n, Outcome::kOffImage);
  std::vector<double> truth_miss(n, kNaN);  // the model against the rendered truth, mm
  const HeadPose& ref_head = reference.pose.head;
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n), [&](const tbb::blocked_range<size_t>& range) {
    for (size_t i = range.begin(); i != range.end(); ++i) {
      const cv::Vec3d v(vertices[i]);
      if (!(std::isfinite(v[0]) && std::isfinite(v[1]) && v[2] > 0)) continue;
      cv::Vec3d d = directions.empty() ? v : cv::Vec3d(directions[i]);
      const double d_norm = cv::norm(d);
      if (!(d_norm > 0 && std::isfinite(d_norm))) continue;
      d /= d_norm;
      cv::Vec2d guess;
      const Sampled sampled = SampleMaterial(xy, (k(0, 0) * v[0] + k(0, 1) * v[1]) / v[2] + k(0, 2),
                                             k(1, 1) * v[1] / v[2] + k(1, 2), &guess);
      if (sampled == Sampled::kOffImage) continue;
      if (sampled == Sampled::kOffSkin) {
        outcome[i] = Outcome::kOffSkin;
        continue;
      }
      const Line line = MakeLine(v, d);
      // The guess's branch of the lips first; the other if that finds no
      // point the head shows (a guess across an open mouth's margin).
      const bool upper = guess[1] <= HeadModel::kMouthY;
      Refined r = RefineOnLine(head, reference.pose, line, guess, upper);
      if (!(r.settled && SeenOnSkin(head, ref_head, r.material))) {
        cv::Vec2d other = guess;
        other[1] = upper ? HeadModel::kMouthY + 0.01 : HeadModel::kMouthY - 0.01;
        r = RefineOnLine(head, reference.pose, line, other, !upper);
        if (!(r.settled && SeenOnSkin(head, ref_head, r.material))) {
          outcome[i] = Outcome::kUnsettled;
          continue;
        }
      }
      const double offset = (v - r.point).dot(d);
      if (!(std::abs(offset) <= options.max_offset_mm)) {
        outcome[i] = Outcome::kTooFar;
        continue;
      }
      bool patch = false;
      const double along = TruthAlongRay(points, xy, k, r.point, &patch);
      const double nearer = cv::norm(r.point) - along;  // > 0: the truth sees something in front
      if (std::isfinite(along) && nearer > options.max_offset_mm) {
        outcome[i] = Outcome::kHidden;
        continue;
      }
      if (patch) truth_miss[i] = std::abs(nearer);
      outcome[i] = Outcome::kKnown;
      t.material_[i] = r.material;
      t.offset_mm_[i] = static_cast<float>(offset);
    }
  });

  VertexTruthSummary& s = t.summary_;
  s.vertices = n;
  std::vector<double> offsets, misses;
  for (size_t i = 0; i < n; ++i) {
    switch (outcome[i]) {
      case Outcome::kKnown:
        ++s.known;
        offsets.push_back(std::abs(t.offset_mm_[i]));
        if (std::isfinite(truth_miss[i])) misses.push_back(truth_miss[i]);
        break;
      case Outcome::kOffImage: ++s.off_image; break;
      case Outcome::kOffSkin: ++s.off_skin; break;
      case Outcome::kUnsettled: ++s.unsettled; break;
      case Outcome::kTooFar: ++s.too_far; break;
      case Outcome::kHidden: ++s.hidden; break;
    }
  }
  s.median_offset_mm = Median(offsets);
  s.median_truth_mm = Median(misses);
  if (s.known == 0) return Status::Error("no vertex lies on the reference truth's skin or lips: " + s.Describe());
  if (!(s.median_truth_mm <= options.max_median_truth_mm)) {
    char m[256];
    std::snprintf(m, sizeof m,
                  "reference pose does not match the reference truth: the head model there is %.3f mm (median) "
                  "from the truth's points_mm, expected under %.3f mm (pose and truth of the same instant?); ",
                  s.median_truth_mm, options.max_median_truth_mm);
    return Status::Error(m + s.Describe());
  }
  return t;
}

void VertexTruth::AtCamera(const HeadModel& head, const ScenePose& pose, std::vector<cv::Vec3f>* out) const {
  out->resize(material_.size());
  const float nan = std::numeric_limits<float>::quiet_NaN();
  tbb::parallel_for(tbb::blocked_range<size_t>(0, material_.size()), [&](const tbb::blocked_range<size_t>& range) {
    for (size_t i = range.begin(); i != range.end(); ++i) {
      const cv::Vec2d& m = material_[i];
      if (!std::isfinite(m[0])) {
        (*out)[i] = cv::Vec3f(nan, nan, nan);
        continue;
      }
      (*out)[i] = cv::Vec3f(pose.cam_from_head_rotation * head.SkinToHead(m, pose.head) + pose.cam_from_head_translation_mm);
    }
  });
}

VertexTruth VertexTruth::FromMaterial(std::vector<cv::Vec2d> material) {
  VertexTruth t;
  t.material_ = std::move(material);
  t.offset_mm_.assign(t.material_.size(), 0.0f);
  t.summary_.vertices = t.summary_.known = t.material_.size();
  return t;
}

void VertexTruth::At(const HeadModel& head, const HeadPose& pose, std::vector<cv::Vec3f>* out) const {
  ScenePose p;
  p.head = pose;
  p.cam_from_head_rotation = ref_rotation_;
  p.cam_from_head_translation_mm = ref_translation_mm_;
  AtCamera(head, p, out);
}

}  // namespace articula::sim
