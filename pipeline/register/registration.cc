#include "pipeline/register/registration.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>

#include <Eigen/Cholesky>
#include <opencv2/imgproc.hpp>

namespace articula::reg {

namespace {

using Clock = std::chrono::steady_clock;
constexpr int kMarkerFitRadius = 5;  // markers' 3D points: a plane over 11x11 pixels (markers.h)
double Ms(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::milli>(b - a).count(); }

DepthField Clone(const DepthField& d) {
  DepthField c;
  c.points_mm = d.points_mm.clone();
  c.texture = d.texture.clone();
  c.valid = d.valid.clone();
  c.proj_column = d.proj_column.clone();
  c.quality = d.quality.clone();
  return c;
}

cv::Point2d Project(const cv::Matx33d& k, const Eigen::Vector3d& p) {
  return {k(0, 0) * p.x() / p.z() + k(0, 2), k(1, 1) * p.y() / p.z() + k(1, 2)};
}

// The mouth markers' bounding box, grown by the margin and clipped to the
// field: a marker the tracker lost is placed by the pose instead.
cv::Rect MouthRect(const std::vector<cv::Point2d>& pixels, int margin, cv::Size size) {
  double x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9;
  for (const auto& p : pixels) {
    x0 = std::min(x0, p.x), y0 = std::min(y0, p.y);
    x1 = std::max(x1, p.x), y1 = std::max(y1, p.y);
  }
  if (pixels.empty()) return {};
  const cv::Rect r(cv::Point(static_cast<int>(std::floor(x0)) - margin, static_cast<int>(std::floor(y0)) - margin),
                   cv::Point(static_cast<int>(std::ceil(x1)) + margin + 1, static_cast<int>(std::ceil(y1)) + margin + 1));
  return r & cv::Rect(cv::Point(0, 0), size);
}

// The face: the surface connected to the rigid markers without a depth
// step over max_jump_mm between neighbouring pixels (cv::floodFill in its
// floating-range mode), so the wall or anything else behind is not face.
void KeepFace(const std::vector<cv::Point2d>& seeds, double max_jump_mm, DepthField* depth) {
  cv::Mat1f z(depth->valid.size());
  for (int y = 0; y < z.rows; ++y)
    for (int x = 0; x < z.cols; ++x) z(y, x) = depth->valid(y, x) ? depth->points_mm(y, x)[2] : 1e9f;
  cv::Mat1b mask = cv::Mat1b::zeros(z.rows + 2, z.cols + 2);
  const float d = static_cast<float>(max_jump_mm);
  for (const auto& s : seeds) {
    const cv::Point p(static_cast<int>(std::lround(s.x)), static_cast<int>(std::lround(s.y)));
    if (p.x < 0 || p.y < 0 || p.x >= z.cols || p.y >= z.rows || !depth->valid(p) || mask(p.y + 1, p.x + 1)) continue;
    cv::floodFill(z, mask, p, 0, nullptr, d, d, 4 | cv::FLOODFILL_MASK_ONLY | (255 << 8));
  }
  const cv::Mat1b face = mask(cv::Rect(1, 1, z.cols, z.rows));
  const cv::Vec3f nan(NAN, NAN, NAN);
  for (int y = 0; y < z.rows; ++y)
    for (int x = 0; x < z.cols; ++x)
      if (depth->valid(y, x) && !face(y, x)) {
        depth->valid(y, x) = 0;
        depth->points_mm(y, x) = nan;
      }
}

// The jaw's move below the mouth: per output (the move's two cell
// coordinates and the radius change) an affine function of the cell, fitted
// by least squares to the markers below the mouth about their centroid,
// its two slopes held towards 0 by a ridge worth one marker 10 mm from
// the centroid, so that two or three markers give the jaw's
// translation and a tilt only where they span one. One marker whose
// residual is over 2 mm is dropped and the fit redone.
struct JawFit {
  bool ok = false;
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  Eigen::Matrix3d coef = Eigen::Matrix3d::Zero();  // rows: value at the centre, d/dcol, d/drow; columns: dx, dy, dr
  Eigen::RowVector3d At(double col, double row) const {
    return Eigen::RowVector3d(1, col - centre.x(), row - centre.y()) * coef;
  }
};

// The fit to the markers not excluded.
JawFit FitJawTo(const std::vector<MarkerMove>& all, const std::vector<bool>& excluded, double cell_mm) {
  const double ridge_cells = 10 / cell_mm;
  JawFit fit;
  double n = 0;
  for (size_t i = 0; i < all.size(); ++i)
    if (!excluded[i]) fit.centre += all[i].weight * Eigen::Vector2d(all[i].cell.x, all[i].cell.y), n += all[i].weight;
  if (n == 0) return fit;
  fit.centre /= n;
  Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d atb = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i < all.size(); ++i) {
    if (excluded[i]) continue;
    const Eigen::Vector3d row(1, all[i].cell.x - fit.centre.x(), all[i].cell.y - fit.centre.y());
    ata += all[i].weight * row * row.transpose();
    atb += all[i].weight * row * all[i].move.transpose();
  }
  ata(1, 1) += ridge_cells * ridge_cells;
  ata(2, 2) += ridge_cells * ridge_cells;
  fit.coef = ata.ldlt().solve(atb);
  fit.ok = true;
  return fit;
}

// The jaw's fit; with four or more markers, the one it misses most is
// dropped when that is by over 2 mm, and the fit redone.
JawFit FitJaw(const std::vector<MarkerMove>& all, double cell_mm, std::vector<bool>* outlier) {
  const double outlier_cells = 2 / cell_mm;
  outlier->assign(all.size(), false);
  const JawFit fit = FitJawTo(all, *outlier, cell_mm);
  if (all.size() < 4) return fit;
  size_t worst = 0;
  double worst_residual = 0;
  for (size_t i = 0; i < all.size(); ++i) {
    const Eigen::RowVector3d r = fit.At(all[i].cell.x, all[i].cell.y) - all[i].move.transpose();
    const double d = std::hypot(r[0], r[1]);
    if (d > worst_residual) worst_residual = d, worst = i;
  }
  if (worst_residual <= outlier_cells) return fit;
  (*outlier)[worst] = true;
  return FitJawTo(all, *outlier, cell_mm);
}

// Each followed marker's move on the grid: its reference cell to where the
// frame's point (a plane fitted around it, markers.h, on the preprocessed
// field, as the reference's) lands after the rigid alignment, and the
// radius change. None for a marker lost, off the
// surface, or whose point is implausibly far along the radius: a skin point
// does not move kMaxRadiusChangeMm along it in speech, so such a point is
// on something else (the mouth's cavity edge).
std::vector<std::optional<MarkerMove>> MarkerMoves(const ReferenceFace& ref, const RigidPose& reference_from_frame,
                                                   const DepthField& depth, const std::vector<TrackedMarker>& markers) {
  constexpr double kMaxRadiusChangeMm = 10;
  std::vector<std::optional<MarkerMove>> moves(markers.size());
  for (size_t i = 0; i < markers.size(); ++i) {
    Eigen::Vector3d p;
    if (!markers[i].found || !MarkerPointFitted(depth, markers[i].pixel, kMarkerFitRadius, &p)) continue;
    double r0 = 0, r1 = 0;
    const cv::Point2d a = ref.grid.CellOf(ref.marker_points_preprocessed[i], &r0);
    const cv::Point2d b = ref.grid.CellOf(reference_from_frame.rotation * p + reference_from_frame.translation, &r1);
    if (std::abs(r1 - r0) > kMaxRadiusChangeMm) continue;
    moves[i] = MarkerMove{a, Eigen::Vector3d(b.x - a.x, b.y - a.y, r1 - r0)};
  }
  return moves;
}

// A first guess of the flow from the markers' moves, spread by
// Gaussian-weighted averaging (normalised convolution) at an eighth of the
// grid's resolution. The markers follow the jaw and lips by template
// matching, which does not care how far they moved; the flow then only
// refines. Far from every marker: below the mouth the jaw's move (FitJaw;
// without a marker there, the last frame's flow), above it 0. The same
// spreading gives the radius change each reference cell should see (the
// jaw swings back as it drops, rounded lips push forward), which the flow
// must not read as motion.
void MarkerFlow(const ReferenceFace& ref, const std::vector<MarkerMove>& moves, double sigma_mm,
                const cv::Mat2f& last_flow, cv::Mat2f* out, cv::Mat1f* radius_change) {
  constexpr int kScale = 8;
  const cv::Size small((ref.grid.cols + kScale - 1) / kScale, (ref.grid.rows + kScale - 1) / kScale);
  double r_mouth = 0;
  const double mouth_row = ref.grid.CellOf(ref.roles.mouth_centre, &r_mouth).y + 3 / ref.grid.height_step_mm;
  std::vector<MarkerMove> jaw_moves;
  for (const auto& m : moves)
    if (m.cell.y > mouth_row) jaw_moves.push_back(m);
  std::vector<bool> jaw_outlier;
  const JawFit jaw = FitJaw(jaw_moves, ref.grid.height_step_mm, &jaw_outlier);
  cv::Mat4f acc(small, cv::Vec4f(0, 0, 0, 0));  // weight * (dx, dy, dr), weight
  for (size_t i = 0, j = 0; i < moves.size(); ++i) {
    const MarkerMove& m = moves[i];
    if (m.cell.y > mouth_row && jaw_outlier[j++]) continue;
    const int x = static_cast<int>(m.cell.x / kScale), y = static_cast<int>(m.cell.y / kScale);
    if (x < 0 || y < 0 || x >= small.width || y >= small.height) continue;
    const float w = static_cast<float>(m.weight);
    acc(y, x) += cv::Vec4f(w * static_cast<float>(m.move[0]), w * static_cast<float>(m.move[1]),
                           w * static_cast<float>(m.move[2]), w);
  }
  const double sigma = sigma_mm / ref.grid.height_step_mm / kScale;
  cv::Mat4f near;
  cv::GaussianBlur(acc, near, cv::Size(), sigma, sigma, cv::BORDER_CONSTANT);
  // Far from every marker (under 20% of one marker's peak weight) the jaw's
  // or the head's motion takes over.
  const float floor = static_cast<float>(0.2 / (2 * M_PI * sigma * sigma));
  cv::Mat2f last_small;
  if (!jaw.ok && !last_flow.empty()) cv::resize(last_flow, last_small, small, 0, 0, cv::INTER_AREA);
  cv::Mat3f flow(small);
  for (int y = 0; y < small.height; ++y)
    for (int x = 0; x < small.width; ++x) {
      const double cx = (x + 0.5) * kScale, cy = (y + 0.5) * kScale;
      Eigen::RowVector3d base = Eigen::RowVector3d::Zero();
      if (cy > mouth_row) {
        if (jaw.ok) base = jaw.At(cx, cy);
        else if (!last_small.empty()) base << last_small(y, x)[0], last_small(y, x)[1], 0;
      }
      const cv::Vec4f v = near(y, x);
      const float w = v[3] + floor;
      flow(y, x) = cv::Vec3f(static_cast<float>((v[0] + floor * base[0]) / w),
                             static_cast<float>((v[1] + floor * base[1]) / w),
                             static_cast<float>((v[2] + floor * base[2]) / w));
    }
  cv::Mat3f full;
  cv::resize(flow, full, ref.grid.size(), 0, 0, cv::INTER_LINEAR);
  cv::Mat planes[3];
  cv::split(full, planes);
  cv::merge(planes, 2, *out);
  *radius_change = planes[2];
}

// The preprocessing the reference and every frame get alike, so that a
// frame equal to the reference, its markers where the reference's are,
// comes out equal to it: the mouth interior removed inside `mouth`, then
// what is not connected to the face (KeepFace from the rigid markers), then
// holes filled. The face is kept after the mouth's removal (which finds
// the lips' inner edges against the teeth behind them) and before the fill
// (which then spans the mouth from lip to lip rather than stopping at
// pieces of teeth the removal left). Measured on the six virtual-rig
// sessions, the 95th percentile with the mouth open is at most 1.49 mm so,
// 1.52 with the face kept first.
Status Preprocess(const cv::Matx33d& k, const RegistrationOptions& options, const std::vector<cv::Point2d>& face_seeds,
                  const cv::Rect& mouth, DepthField* depth, preprocess::MouthInteriorResult* mouth_result,
                  preprocess::HoleFillResult* fill_result) {
  if (mouth.area() > 0) {
    if (Status s = preprocess::RemoveMouthInterior(mouth, options.mouth, depth, mouth_result); !s) return s;
  } else {
    mouth_result->removed_pixels = 0;
    mouth_result->removed.create(depth->valid.size());
    mouth_result->removed.setTo(0);
  }
  KeepFace(face_seeds, options.map.max_depth_jump_mm, depth);
  return preprocess::FillHoles(k, options.fill, depth, fill_result);
}

}  // namespace

bool RegistrationOptions::IsValid(std::string* error) const {
  if (!detect.IsValid(error) || !track.IsValid(error) || !roles.IsValid(error) || !rigid.IsValid(error) ||
      !match.IsValid(error) || !mouth.IsValid(error) || !fill.IsValid(error) || !grid.IsValid(error) || !map.IsValid(error) ||
      !flow.IsValid(error) || !follow.IsValid(error) || !confirm.IsValid(error))
    return false;
  if (!(lost_marker_weight >= 0 && lost_marker_weight <= 1)) {
    *error = "registration: lost_marker_weight must be in [0, 1], got " + std::to_string(lost_marker_weight);
    return false;
  }
  if (mouth_margin_px < 0 || mouth_margin_px > 100) {
    *error = "registration: mouth_margin_px must be in 0..100, got " + std::to_string(mouth_margin_px);
    return false;
  }
  if (!(radius_weight > 0)) {
    *error = "registration: radius_weight must be positive, got " + std::to_string(radius_weight);
    return false;
  }
  if (min_rigid_followed < rigid.min_markers) {
    *error = "registration: min_rigid_followed must be at least rigid.min_markers (" +
             std::to_string(rigid.min_markers) + "), got " + std::to_string(min_rigid_followed);
    return false;
  }
  if (vertex_step < 1 || vertex_step > 16) {
    *error = "registration: vertex_step must be in 1..16, got " + std::to_string(vertex_step);
    return false;
  }
  return true;
}

RegistrationOptions RegistrationOptionsForCell(double cell_mm) {
  RegistrationOptions o;
  const double defaults = o.grid.cell_mm;
  const double scale = cell_mm / defaults;
  o.grid.cell_mm = cell_mm;
  o.vertex_step = std::max(1, static_cast<int>(std::lround(o.vertex_step / scale)));
  o.shading_sigma_cells /= scale;
  o.flow.min_eigen *= scale * scale;
  return o;
}

void FlowImage(const CylinderImage& image, double radius_weight, double shading_sigma, cv::Mat2f* out) {
  out->create(image.radius.size());
  const float w = static_cast<float>(radius_weight);
  // The grey channel divided by its valid-weighted local mean (times 128):
  // the projector's shading of the face changes as the head moves, by a
  // factor that varies slowly over it; the texture's contrast stays. The
  // mean is two passes of a box filter (variance (k^2 - 1) / 6, the
  // Gaussian's for k = sqrt(6 sigma^2 + 1)): its cost does not grow with
  // sigma as a Gaussian kernel's does.
  thread_local cv::Mat2f kept;  // (grey * valid, valid), kept between calls
  cv::Mat2f& sums = kept;       // (the workers below must see this thread's)
  const bool shade = shading_sigma > 0;
  const int rows = image.radius.rows, cols = image.radius.cols;
  if (shade) {
    sums.create(image.radius.size());
    cv::parallel_for_(cv::Range(0, rows), [&](const cv::Range& range) {
      for (int r = range.start; r < range.end; ++r) {
        const float* grey = image.grey[r];
        const uint8_t* ok = image.valid[r];
        cv::Vec2f* o = sums[r];
        for (int c = 0; c < cols; ++c) o[c] = ok[c] ? cv::Vec2f(grey[c], 1.0f) : cv::Vec2f(0, 0);
      }
    });
    int k = static_cast<int>(std::lround(std::sqrt(6 * shading_sigma * shading_sigma + 1)));
    k += 1 - k % 2;
    for (int pass = 0; pass < 2; ++pass)
      cv::boxFilter(sums, sums, -1, cv::Size(k, k), cv::Point(-1, -1), true, cv::BORDER_CONSTANT);
  }
  cv::parallel_for_(cv::Range(0, rows), [&](const cv::Range& range) {
    for (int r = range.start; r < range.end; ++r) {
      const float* rad = image.radius[r];
      const float* grey = image.grey[r];
      const uint8_t* ok = image.valid[r];
      const cv::Vec2f* m = shade ? sums[r] : nullptr;
      cv::Vec2f* o = (*out)[r];
      for (int c = 0; c < cols; ++c) {
        if (!ok[c]) {
          o[c] = cv::Vec2f(0, 0);
          continue;
        }
        float g = grey[c];
        if (shade) g = 128 * g * m[c][1] / std::max(m[c][0], 1e-3f);
        o[c] = cv::Vec2f(w * rad[c], g);
      }
    }
  });
}

void ReferenceFace::BuildMesh(int vertex_step) {
  vertex_cells.clear();
  mesh.vertices_mm.clear();
  mesh.grey.clear();
  mesh.faces.clear();
  const int gc = (grid.cols + vertex_step - 1) / vertex_step, gr = (grid.rows + vertex_step - 1) / vertex_step;
  cv::Mat1i index(gr, gc, -1);
  for (int r = 0; r < gr; ++r)
    for (int c = 0; c < gc; ++c) {
      const int cr = r * vertex_step, cc = c * vertex_step;
      if (!crop(cr, cc) || !image.valid(cr, cc)) continue;
      index(r, c) = static_cast<int>(vertex_cells.size());
      vertex_cells.emplace_back(cc, cr);
      mesh.vertices_mm.push_back(grid.PointAt(cc, cr, image.radius(cr, cc)).cast<float>());
      mesh.grey.push_back(cv::saturate_cast<uint8_t>(image.grey(cr, cc)));
    }
  // Faces counter-clockwise seen from outside the cylinder (from the
  // camera): columns grow toward +x, rows toward +y (down).
  for (int r = 0; r + 1 < gr; ++r)
    for (int c = 0; c + 1 < gc; ++c) {
      const int a = index(r, c), b = index(r, c + 1), d = index(r + 1, c), e = index(r + 1, c + 1);
      if (a >= 0 && d >= 0 && b >= 0) mesh.faces.emplace_back(a, d, b);
      if (b >= 0 && d >= 0 && e >= 0) mesh.faces.emplace_back(b, d, e);
    }
}

Expected<ReferenceFace> MakeReference(const DepthField& depth, const cv::Matx33d& camera_matrix,
                                      const RegistrationOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) return Status::Error(error);
  ReferenceFace ref;
  ref.camera_matrix = camera_matrix;
  ref.marker_texture = depth.texture.clone();
  auto found = DetectMarkers(depth, options.detect);
  if (!found) return found.status();
  // Markers without surface under them cannot anchor anything.
  for (const auto& m : *found) {
    Eigen::Vector3d p;
    if (!MarkerPointFitted(depth, m.pixel, kMarkerFitRadius, &p)) continue;
    ref.markers.push_back(m);
    ref.marker_points.push_back(p);
  }
  // The roles, the preprocessing (its mouth rectangle and the face's seeds
  // come from the markers) and the templates' mask; then the markers the
  // tracker loses at their own place in this frame are left out, and all
  // is done again without them, until every one is found.
  preprocess::MouthInteriorResult mouth_result;
  preprocess::HoleFillResult fill_result;
  for (;;) {
    auto roles = AssignMarkerRoles(ref.marker_points, options.roles);
    if (!roles)
      return Status::Error("reference frame: " + std::to_string(ref.markers.size()) +
                           " markers found on its surface; " + roles.message());
    ref.roles = *roles;
    std::vector<cv::Point2d> pixels, mouth, seeds;
    for (size_t i = 0; i < ref.markers.size(); ++i) {
      pixels.push_back(ref.markers[i].pixel);
      if (ref.roles.mouth[i]) mouth.push_back(ref.markers[i].pixel);
      if (ref.roles.rigid[i]) seeds.push_back(ref.markers[i].pixel);
    }
    ref.depth = Clone(depth);
    if (Status s = Preprocess(camera_matrix, options, seeds,
                              MouthRect(mouth, options.mouth_margin_px, depth.valid.size()), &ref.depth,
                              &mouth_result, &fill_result);
        !s)
      return Status::Error("reference frame: " + s.message());
    ref.marker_mask = depth.valid & ~mouth_result.removed;
    const auto self = TrackMarkersFrom(ref.marker_texture, pixels, depth.texture, pixels, options.track, &depth.valid,
                                       &ref.marker_mask);
    size_t kept = 0;
    for (size_t i = 0; i < self.size(); ++i) {
      if (!self[i].found) continue;
      ref.markers[kept] = ref.markers[i];
      ref.marker_points[kept] = ref.marker_points[i];
      ++kept;
    }
    if (kept == self.size()) break;
    ref.markers.resize(kept);
    ref.marker_points.resize(kept);
  }
  for (size_t i = 0; i < ref.markers.size(); ++i) {
    // As captured where the preprocessed field has no surface under it (a
    // frame equal to the reference has none there either: no move).
    Eigen::Vector3d p = ref.marker_points[i];
    MarkerPointFitted(ref.depth, ref.markers[i].pixel, kMarkerFitRadius, &p);
    ref.marker_points_preprocessed.push_back(p);
  }
  auto grid = MakeCylinderGrid(ref.depth, options.grid);
  if (!grid) return Status::Error("reference frame: " + grid.message());
  ref.grid = *grid;
  MapToCylinder(ref.depth, RigidPose(), ref.grid, options.map, &ref.image);
  FlowImage(ref.image, options.radius_weight, options.shading_sigma_cells, &ref.flow_image);
  ref.crop = ref.image.valid.clone();
  ref.BuildMesh(options.vertex_step);
  return ref;
}

std::vector<TrackedMarker> ReferenceMarkers(const ReferenceFace& reference) {
  std::vector<TrackedMarker> m;
  for (const auto& r : reference.markers) m.push_back({r.pixel, true, 0});
  return m;
}

Expected<std::vector<TrackedMarker>> AcquireMarkers(const ReferenceFace& reference, const DepthField& depth,
                                                    const RegistrationOptions& options) {
  auto found = DetectMarkers(depth, options.detect);
  if (!found) return found.status();
  std::vector<Eigen::Vector3d> points;
  std::vector<cv::Point2d> pixels;
  for (const auto& m : *found) {
    Eigen::Vector3d p;
    if (!MarkerPointFitted(depth, m.pixel, kMarkerFitRadius, &p)) continue;
    points.push_back(p);
    pixels.push_back(m.pixel);
  }
  auto match = MatchMarkers(reference.marker_points, points, options.match);
  if (!match)
    return Status::Error("markers: " + std::to_string(points.size()) +
                         " found on the surface do not match the reference's " +
                         std::to_string(reference.marker_points.size()) + " (" + match.message() + ")");
  std::vector<TrackedMarker> markers(reference.markers.size());
  for (size_t i = 0; i < markers.size(); ++i) {
    const int j = match->frame_of_reference[i];
    if (j >= 0) markers[i] = {pixels[static_cast<size_t>(j)], true, 0};
  }
  return markers;
}

void Registrar::Restart(std::vector<TrackedMarker> markers) {
  markers_ = std::move(markers);
  before_.clear();
  patches_.clear();
  last_moves_.clear();
  before_moves_.clear();
  have_pose_ = false;
  last_flow_.release();
}

int Registrar::rigid_markers_followed() const {
  int n = 0;
  for (size_t i = 0; i < markers_.size(); ++i) n += (markers_[i].found && reference_.roles.rigid[i]) ? 1 : 0;
  return n;
}

Registrar::Registrar(const ReferenceFace& reference, const RegistrationOptions& options,
                     std::vector<TrackedMarker> start)
    : reference_(reference), options_(options), markers_(std::move(start)) {}

TrackedMarker Registrar::FindNonRigid(size_t i, std::initializer_list<cv::Point2d> centres,
                                      const DepthField& depth) const {
  cv::Point2d searched(NAN, NAN);
  for (const cv::Point2d& centre : centres) {
    // A marker standing still has its prediction where it was: one search.
    if (!std::isfinite(centre.x) || centre == searched) continue;
    searched = centre;
    const TrackedMarker m =
        TrackMarkersFrom(patches_[i], {patch_anchor_[i]}, depth.texture, {centre}, options_.follow, &depth.valid)[0];
    if (!m.found) continue;
    const TrackedMarker confirmed =
        TrackMarkersFrom(reference_.marker_texture, {reference_.markers[i].pixel}, depth.texture, {m.pixel},
                         options_.confirm, &depth.valid, &reference_.marker_mask)[0];
    if (confirmed.found) return confirmed;
  }
  return TrackedMarker();
}

Status Registrar::Register(const DepthField& depth, FrameRegistration* out) {
  const auto t0 = Clock::now();
  const ReferenceFace& ref = reference_;
  if (depth.texture.size() != ref.depth.texture.size())
    return Status::Error("registration: the frame is " + std::to_string(depth.width()) + "x" +
                         std::to_string(depth.height()) + " but the reference " + std::to_string(ref.depth.width()) +
                         "x" + std::to_string(ref.depth.height()));
  // 1. Markers: the reference's templates, searched for where each was.
  const size_t n = ref.markers.size();
  predicted_.assign(n, cv::Point2d(NAN, NAN));
  std::vector<cv::Point2d> source(n);
  for (size_t i = 0; i < n; ++i) {
    source[i] = ref.markers[i].pixel;
    if (markers_[i].found) {
      predicted_[i] = markers_[i].pixel;
      if (i < before_.size() && std::isfinite(before_[i].x)) predicted_[i] += markers_[i].pixel - before_[i];
      continue;
    }
    if (!have_pose_) continue;
    Eigen::Vector3d at = ref.marker_points[i];  // the reference head frame
    double radius = 0, grey = 0;
    const cv::Point2d cell = ref.grid.CellOf(at, &radius);
    const int c = static_cast<int>(std::lround(cell.x)), r = static_cast<int>(std::lround(cell.y));
    if (!last_flow_.empty() && c >= 0 && r >= 0 && c < last_flow_.cols && r < last_flow_.rows) {
      const cv::Vec2f f = last_flow_(r, c);
      if (SampleCylinder(last_image_, cell.x + f[0], cell.y + f[1], &radius, &grey))
        at = ref.grid.PointAt(cell.x + f[0], cell.y + f[1], radius);
    }
    predicted_[i] = Project(ref.camera_matrix, last_frame_from_reference_.rotation * at + last_frame_from_reference_.translation);
  }
  before_.assign(n, cv::Point2d(NAN, NAN));
  for (size_t i = 0; i < n; ++i)
    if (markers_[i].found) before_[i] = markers_[i].pixel;
  // The rigid markers with the reference's templates. The others (lips,
  // jaw, cheeks) change their look as the skin under them stretches and
  // turns, so with the template cut where each was last found (their drift
  // only moves the flow's first guess and the mouth rectangle, never the
  // pose): searched for where its speed puts it and, lost there, where it
  // was (the lips turn around, opening then closing, within a frame), then
  // pulled back to the reference's template within a few pixels, and kept
  // only where that matches (RegistrationOptions::follow and confirm): a
  // chain of templates drifts, and can walk off its marker onto plain skin
  // and follow that.
  std::vector<cv::Point2d> rigid_predicted(n, cv::Point2d(NAN, NAN));
  for (size_t i = 0; i < n; ++i)
    if (ref.roles.rigid[i] || patches_.size() != n || patches_[i].empty()) rigid_predicted[i] = predicted_[i];
  markers_ = TrackMarkersFrom(ref.marker_texture, source, depth.texture, rigid_predicted, options_.track, &depth.valid,
                              &ref.marker_mask);
  if (patches_.size() == n)
    for (size_t i = 0; i < n; ++i) {
      if (std::isfinite(rigid_predicted[i].x) || patches_[i].empty()) continue;
      markers_[i] = FindNonRigid(i, {predicted_[i], last_seen_[i]}, depth);
    }
  // Each marker's template where it was found, a little larger than
  // template_px so that the template fits around its sub-pixel centre.
  patches_.resize(n);
  patch_anchor_.resize(n);
  last_seen_.resize(n);
  const int side = options_.follow.template_px + 4;
  const cv::Rect image_rect(cv::Point(0, 0), depth.texture.size());
  for (size_t i = 0; i < n; ++i) {
    if (!markers_[i].found || ref.roles.rigid[i]) continue;
    const cv::Point2d& p = markers_[i].pixel;
    const cv::Rect r(static_cast<int>(std::lround(p.x)) - side / 2, static_cast<int>(std::lround(p.y)) - side / 2,
                     side, side);
    if ((r & image_rect) != r) continue;
    depth.texture(r).copyTo(patches_[i]);
    patch_anchor_[i] = p - cv::Point2d(r.tl());
    last_seen_[i] = p;
  }
  out->markers = markers_;
  const auto t1 = Clock::now();

  // 2. The head pose from the rigid markers on surface.
  std::vector<Eigen::Vector3d> points(n, Eigen::Vector3d::Zero());
  std::vector<bool> usable(n, false);
  for (size_t i = 0; i < n; ++i)
    usable[i] = ref.roles.rigid[i] && markers_[i].found && MarkerPointFitted(depth, markers_[i].pixel, kMarkerFitRadius, &points[i]);
  auto rigid = AlignRigid(ref.marker_points, points, &usable, options_.rigid);
  if (!rigid) return Status::Error("registration: head pose: " + rigid.message());
  out->rigid = *rigid;
  out->frame_from_reference = rigid->frame_from_reference;
  last_frame_from_reference_ = rigid->frame_from_reference;
  have_pose_ = true;
  const auto t2 = Clock::now();

  // 3. Mouth interior out, the face kept, holes filled.
  std::vector<cv::Point2d> mouth, face_seeds;
  for (size_t i = 0; i < n; ++i) {
    if (ref.roles.mouth[i])
      mouth.push_back(markers_[i].found
                          ? markers_[i].pixel
                          : Project(ref.camera_matrix, out->frame_from_reference.rotation * ref.marker_points[i] + out->frame_from_reference.translation));
    if (ref.roles.rigid[i] && markers_[i].found) face_seeds.push_back(markers_[i].pixel);
  }
  out->mouth_rect = MouthRect(mouth, options_.mouth_margin_px, depth.valid.size());
  // Copied into the result's buffers, kept from frame to frame.
  depth.points_mm.copyTo(out->depth.points_mm);
  depth.texture.copyTo(out->depth.texture);
  depth.valid.copyTo(out->depth.valid);
  depth.proj_column.copyTo(out->depth.proj_column);
  depth.quality.copyTo(out->depth.quality);
  if (Status s = Preprocess(ref.camera_matrix, options_, face_seeds, out->mouth_rect, &out->depth, &out->mouth,
                            &out->fill);
      !s)
    return Status::Error("registration: " + s.message());
  const auto t3 = Clock::now();

  // 4. Onto the reference grid, in the reference head frame.
  const RigidPose reference_from_frame = Inverse(out->frame_from_reference);
  MapToCylinder(out->depth, reference_from_frame, ref.grid, options_.map, &out->image);
  FlowImage(out->image, options_.radius_weight, options_.shading_sigma_cells, &out->flow_image);
  const auto t4 = Clock::now();

  // 5. Flow from the reference to the frame, started from the markers'.
  // A marker followed into the last frame and lost in this one still
  // says where its skin went: its last move carried on at its last speed,
  // at less weight (RegistrationOptions::lost_marker_weight).
  const auto measured = MarkerMoves(ref, reference_from_frame, out->depth, markers_);
  std::vector<MarkerMove> moves;
  for (size_t i = 0; i < n; ++i) {
    if (measured[i]) {
      moves.push_back(*measured[i]);
    } else if (options_.lost_marker_weight > 0 && i < last_moves_.size() && last_moves_[i]) {
      MarkerMove m = *last_moves_[i];
      if (i < before_moves_.size() && before_moves_[i]) m.move += m.move - before_moves_[i]->move;
      m.weight = options_.lost_marker_weight;
      moves.push_back(m);
    }
  }
  before_moves_ = last_moves_;
  last_moves_ = measured;
  cv::Mat1f radius_change;
  MarkerFlow(ref, moves, options_.marker_flow_sigma_mm, last_flow_, &out->initial_flow, &radius_change);
  // The reference as the frame should look where the markers say: its
  // radius channel moved by the radius change, which is not motion.
  ref.flow_image.copyTo(reference_image_);
  const float w = static_cast<float>(options_.radius_weight);
  for (int r = 0; r < reference_image_.rows; ++r) {
    cv::Vec2f* o = reference_image_[r];
    const float* dr = radius_change[r];
    const uint8_t* ok = ref.image.valid[r];
    for (int c = 0; c < reference_image_.cols; ++c)
      if (ok[c]) o[c][0] += w * dr[c];
  }
  if (Status s = ComputeFlow(reference_image_, ref.image.valid, out->flow_image, out->image.valid,
                             &out->initial_flow, options_.flow, &out->flow);
      !s)
    return Status::Error("registration: flow: " + s.message());
  last_flow_ = out->flow.flow;  // shares the result's buffer: read at the next frame's start, before the flow rewrites it
  out->image.radius.copyTo(last_image_.radius);
  out->image.valid.copyTo(last_image_.valid);
  out->image.grey.copyTo(last_image_.grey);
  const auto t5 = Clock::now();

  // 6. The reference's vertices on the frame's surface.
  const size_t v = ref.vertex_cells.size();
  out->shape.assign(3 * v, std::numeric_limits<float>::quiet_NaN());
  out->texture.assign(v, 0.0f);
  out->vertex_valid.assign(v, 0);
  out->valid_vertices = 0;
  for (size_t i = 0; i < v; ++i) {
    const cv::Point cell = ref.vertex_cells[i];
    const cv::Vec2f f = out->flow.flow(cell);
    const double col = cell.x + f[0], row = cell.y + f[1];
    double radius = 0, grey = 0;
    if (!SampleCylinder(out->image, col, row, &radius, &grey)) continue;
    const Eigen::Vector3d p = ref.grid.PointAt(col, row, radius);
    out->shape[3 * i] = static_cast<float>(p.x());
    out->shape[3 * i + 1] = static_cast<float>(p.y());
    out->shape[3 * i + 2] = static_cast<float>(p.z());
    out->texture[i] = static_cast<float>(grey);
    out->vertex_valid[i] = 1;
    ++out->valid_vertices;
  }
  const auto t6 = Clock::now();
  out->times = {Ms(t0, t1), Ms(t1, t2), Ms(t2, t3), Ms(t3, t4), Ms(t4, t5), Ms(t5, t6)};
  return Status::Ok();
}

}  // namespace articula::reg
