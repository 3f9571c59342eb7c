#include "pipeline/register/cylinder_map.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace articula::reg {

cv::Point2d CylinderGrid::CellOf(const Eigen::Vector3d& p, double* radius) const {
  const double dx = p.x() - axis_x_mm, dz = axis_z_mm - p.z();
  *radius = std::hypot(dx, dz);
  return {(std::atan2(dx, dz) - angle0_rad) / angle_step_rad, (p.y() - height0_mm) / height_step_mm};
}

Eigen::Vector3d CylinderGrid::PointAt(double col, double row, double radius) const {
  const double a = angle0_rad + col * angle_step_rad;
  return {axis_x_mm + radius * std::sin(a), height0_mm + row * height_step_mm, axis_z_mm - radius * std::cos(a)};
}

bool CylinderGridOptions::IsValid(std::string* error) const {
  if (!(cell_mm > 0.05 && cell_mm < 10)) {
    *error = "cylinder grid: cell_mm must be in (0.05, 10) mm, got " + std::to_string(cell_mm);
    return false;
  }
  if (!(axis_depth_mm > 10)) {
    *error = "cylinder grid: axis_depth_mm must exceed 10 mm, got " + std::to_string(axis_depth_mm);
    return false;
  }
  if (!(chin_margin_mm >= 0 && chin_margin_mm <= 100)) {
    *error = "cylinder grid: chin_margin_mm must be in 0..100 mm, got " + std::to_string(chin_margin_mm);
    return false;
  }
  if (margin_cells < 0) {
    *error = "cylinder grid: margin_cells must not be negative, got " + std::to_string(margin_cells);
    return false;
  }
  return true;
}

bool CylinderMapOptions::IsValid(std::string* error) const {
  if (!(max_depth_jump_mm > 0)) {
    *error = "cylinder map: max_depth_jump_mm must be positive, got " + std::to_string(max_depth_jump_mm);
    return false;
  }
  return true;
}

RigidPose Inverse(const RigidPose& b_from_a) {
  RigidPose inv;
  inv.rotation = b_from_a.rotation.transpose();
  inv.translation = -(inv.rotation * b_from_a.translation);
  return inv;
}

Expected<CylinderGrid> MakeCylinderGrid(const DepthField& reference, const CylinderGridOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) return Status::Error(error);
  std::vector<double> xs, zs;
  for (int y = 0; y < reference.height(); ++y)
    for (int x = 0; x < reference.width(); ++x)
      if (reference.valid(y, x)) {
        const cv::Vec3f& p = reference.points_mm(y, x);
        xs.push_back(p[0]);
        zs.push_back(p[2]);
      }
  if (xs.size() < 1000)
    return Status::Error("cylinder grid: the reference has " + std::to_string(xs.size()) +
                         " valid pixels (expected a face: at least 1000)");
  const auto median = [](std::vector<double>& v) {
    std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
    return v[v.size() / 2];
  };
  CylinderGrid g;
  g.axis_x_mm = median(xs);
  g.axis_z_mm = median(zs) + options.axis_depth_mm;
  // The extent of the surface in angle and height, and its median radius
  // (which sets the angular step for cell_mm on the face).
  double a_min = 1e9, a_max = -1e9, h_min = 1e9, h_max = -1e9;
  std::vector<double> radii;
  radii.reserve(xs.size());
  g.angle0_rad = 0;
  g.angle_step_rad = 1;
  g.height0_mm = 0;
  g.height_step_mm = 1;
  for (int y = 0; y < reference.height(); ++y)
    for (int x = 0; x < reference.width(); ++x)
      if (reference.valid(y, x)) {
        const cv::Vec3f& p = reference.points_mm(y, x);
        double r = 0;
        const cv::Point2d c = g.CellOf({p[0], p[1], p[2]}, &r);
        a_min = std::min(a_min, c.x), a_max = std::max(a_max, c.x);
        h_min = std::min(h_min, c.y), h_max = std::max(h_max, c.y);
        radii.push_back(r);
      }
  g.angle_step_rad = options.cell_mm / median(radii);
  g.height_step_mm = options.cell_mm;
  g.angle0_rad = a_min - options.margin_cells * g.angle_step_rad;
  g.height0_mm = h_min - options.margin_cells * g.height_step_mm;
  g.cols = static_cast<int>(std::ceil((a_max - a_min) / g.angle_step_rad)) + 2 * options.margin_cells + 1;
  g.rows = static_cast<int>(std::ceil((h_max - h_min + options.chin_margin_mm) / g.height_step_mm)) +
           2 * options.margin_cells + 1;
  return g;
}

namespace {

// atan2(y, x) in single precision without branches, so that the projection
// loop vectorises (glibc's atan2f is a call per pixel, half of the
// projection's time): the octant reduced to |t| <= tan(pi/8), then Cephes'
// atanf polynomial. Error under 2e-7 rad (float's own rounding at 1 rad is
// 6e-8), against cells of ~0.005 rad.
inline float FastAtan2(float y, float x) {
  constexpr float kPi = 3.14159265358979f;
  const float ay = std::abs(y), ax = std::abs(x);
  const float mn = std::min(ay, ax), mx = std::max(ay, ax);
  // atan(mn / mx) in [0, pi/4]; above tan(pi/8) as pi/4 + atan((mn - mx) / (mn + mx)).
  const bool upper = mn > 0.414213562f * mx;
  const float t = (upper ? mn - mx : mn) / std::max(upper ? mn + mx : mx, std::numeric_limits<float>::min());
  const float z = t * t;
  float a = (((8.05374449538e-2f * z - 1.38776856032e-1f) * z + 1.99777106478e-1f) * z - 3.33329491539e-1f) * z * t + t;
  a = upper ? a + 0.25f * kPi : a;
  a = ay > ax ? 0.5f * kPi - a : a;
  a = x < 0 ? kPi - a : a;
  return std::copysign(a, y);
}

// One triangle into the band [row0, row1) of `out`: cells at integer
// coordinates inside it get radius and grey interpolated barycentrically,
// unless a larger radius is already there.
inline void Raster(const cv::Vec4f& a, const cv::Vec4f& b, const cv::Vec4f& c, int row0, int row1,
                   CylinderImage* out) {
  // The band and the cells first: most triangles reach no cell of the band.
  const int r_lo = std::max(row0, static_cast<int>(std::ceil(std::min({a[1], b[1], c[1]}))));
  const int r_hi = std::min(row1 - 1, static_cast<int>(std::floor(std::max({a[1], b[1], c[1]}))));
  if (r_lo > r_hi) return;
  const int c_lo = std::max(0, static_cast<int>(std::ceil(std::min({a[0], b[0], c[0]}))));
  const int c_hi = std::min(out->radius.cols - 1, static_cast<int>(std::floor(std::max({a[0], b[0], c[0]}))));
  if (c_lo > c_hi) return;
  const float area = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
  if (std::abs(area) < 1e-9f) return;
  const float inv = 1.0f / area;
  constexpr float kEdge = -1e-5f;  // cells on a shared edge belong to both triangles (the values agree)
  for (int r = r_lo; r <= r_hi; ++r) {
    float* rad = out->radius[r];
    float* grey = out->grey[r];
    for (int col = c_lo; col <= c_hi; ++col) {
      const float px = static_cast<float>(col), py = static_cast<float>(r);
      const float wb = ((px - a[0]) * (c[1] - a[1]) - (py - a[1]) * (c[0] - a[0])) * inv;
      const float wc = ((b[0] - a[0]) * (py - a[1]) - (b[1] - a[1]) * (px - a[0])) * inv;
      const float wa = 1.0f - wb - wc;
      if (wa < kEdge || wb < kEdge || wc < kEdge) continue;
      const float radius = wa * a[2] + wb * b[2] + wc * c[2];
      if (radius <= rad[col]) continue;
      rad[col] = radius;
      grey[col] = wa * a[3] + wb * b[3] + wc * c[3];
    }
  }
}

}  // namespace

void MapToCylinder(const DepthField& depth, const RigidPose& reference_from_frame, const CylinderGrid& grid,
                   const CylinderMapOptions& options, CylinderImage* out) {
  const int w = depth.width(), h = depth.height();
  out->radius.create(grid.rows, grid.cols);
  out->grey.create(grid.rows, grid.cols);
  out->valid.create(grid.rows, grid.cols);
  if (w < 2 || h < 2) {
    out->radius.setTo(std::numeric_limits<float>::quiet_NaN());
    out->grey.setTo(0);
    out->valid.setTo(0);
    return;
  }
  // Three passes: each pixel's place on the grid; each quad's whether it is
  // surface and the grid rows each run of quads reaches; then bands of grid
  // rows, each visiting only the runs that reach it.
  constexpr int kRun = CylinderImage::kQuadRun;
  const int runs = (w - 1 + kRun - 1) / kRun;
  out->projected.create(h, w);
  out->on_grid.create(h, w);
  out->quad.create(h - 1, w - 1);
  out->run_rows.create(h - 1, runs + 1);
  // Single precision: cells are 0.5 mm and radii ~100 mm, far above float's
  // 1e-5 mm at that scale.
  const Eigen::Matrix3f Rf = reference_from_frame.rotation.cast<float>();
  const Eigen::Vector3f tf = reference_from_frame.translation.cast<float>();
  const float r00 = Rf(0, 0), r01 = Rf(0, 1), r02 = Rf(0, 2), r10 = Rf(1, 0), r11 = Rf(1, 1), r12 = Rf(1, 2),
              r20 = Rf(2, 0), r21 = Rf(2, 1), r22 = Rf(2, 2), t0 = tf.x(), t1 = tf.y(), t2 = tf.z();
  const float ax = static_cast<float>(grid.axis_x_mm), az = static_cast<float>(grid.axis_z_mm);
  const float a0 = static_cast<float>(grid.angle0_rad), inv_da = static_cast<float>(1 / grid.angle_step_rad);
  const float h0 = static_cast<float>(grid.height0_mm), inv_dh = static_cast<float>(1 / grid.height_step_mm);
  const float cols = static_cast<float>(grid.cols), rows = static_cast<float>(grid.rows);
  cv::Mat1b& on_grid = out->on_grid;
  cv::Mat4f& proj = out->projected;
  tbb::parallel_for(tbb::blocked_range<int>(0, h, 16), [&](const tbb::blocked_range<int>& range) {
    constexpr int kChunk = 64;  // the vectorised part's results, on the stack
    float col_s[kChunk], row_s[kChunk], rad_s[kChunk];
    for (int y = range.begin(); y < range.end(); ++y) {
      const cv::Vec3f* p = depth.points_mm[y];
      const uint8_t* v = depth.valid[y];
      const uint8_t* g = depth.texture[y];
      cv::Vec4f* o = proj[y];
      uint8_t* use = on_grid[y];
      for (int x0 = 0; x0 < w; x0 += kChunk) {
        const int n = std::min(kChunk, w - x0);
        // Every pixel, valid or not (NaN in, NaN out): no branch, so it vectorises.
        for (int i = 0; i < n; ++i) {
          const float px = p[x0 + i][0], py = p[x0 + i][1], pz = p[x0 + i][2];
          const float qx = r00 * px + r01 * py + r02 * pz + t0;
          const float qy = r10 * px + r11 * py + r12 * pz + t1;
          const float qz = r20 * px + r21 * py + r22 * pz + t2;
          const float dx = qx - ax, dz = az - qz;
          col_s[i] = (FastAtan2(dx, dz) - a0) * inv_da;
          row_s[i] = (qy - h0) * inv_dh;
          rad_s[i] = std::sqrt(dx * dx + dz * dz);
        }
        for (int i = 0; i < n; ++i) {
          const int x = x0 + i;
          const float col = col_s[i], row = row_s[i];
          // Off the grid (the wall behind the head, beyond the axis): not rasterised.
          use[x] = v[x] && col > -2 && col < cols + 1 && row > -2 && row < rows + 1 ? 255 : 0;
          if (use[x]) o[x] = cv::Vec4f(col, row, rad_s[i], g[x]);
        }
      }
    }
  });
  const float jump = static_cast<float>(options.max_depth_jump_mm);
  const float inf = std::numeric_limits<float>::infinity();
  tbb::parallel_for(tbb::blocked_range<int>(0, h - 1, 16), [&](const tbb::blocked_range<int>& range) {
    for (int y = range.begin(); y < range.end(); ++y) {
      const uint8_t* v0 = on_grid[y];
      const uint8_t* v1 = on_grid[y + 1];
      const cv::Vec3f* p0 = depth.points_mm[y];
      const cv::Vec3f* p1 = depth.points_mm[y + 1];
      const cv::Vec4f* o0 = proj[y];
      const cv::Vec4f* o1 = proj[y + 1];
      uint8_t* q = out->quad[y];
      cv::Vec2f* rr = out->run_rows[y];
      float row_lo = inf, row_hi = -inf;
      for (int k = 0; k < runs; ++k) {
        float lo = inf, hi = -inf;
        for (int x = k * kRun; x < std::min(w - 1, (k + 1) * kRun); ++x) {
          q[x] = 0;
          if (!(v0[x] && v0[x + 1] && v1[x] && v1[x + 1])) continue;
          const float z_lo = std::min({p0[x][2], p0[x + 1][2], p1[x][2], p1[x + 1][2]});
          const float z_hi = std::max({p0[x][2], p0[x + 1][2], p1[x][2], p1[x + 1][2]});
          if (z_hi - z_lo > jump) continue;
          q[x] = 255;
          lo = std::min({lo, o0[x][1], o0[x + 1][1], o1[x][1], o1[x + 1][1]});
          hi = std::max({hi, o0[x][1], o0[x + 1][1], o1[x][1], o1[x + 1][1]});
        }
        rr[k] = cv::Vec2f(lo, hi);
        row_lo = std::min(row_lo, lo);
        row_hi = std::max(row_hi, hi);
      }
      rr[runs] = cv::Vec2f(row_lo, row_hi);
    }
  });
  constexpr int kBand = 16;
  const int bands = (grid.rows + kBand - 1) / kBand;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  tbb::parallel_for(tbb::blocked_range<int>(0, bands, 1), [&](const tbb::blocked_range<int>& range) {
    for (int band = range.begin(); band < range.end(); ++band) {
      const int row0 = band * kBand, row1 = std::min(grid.rows, row0 + kBand);
      for (int r = row0; r < row1; ++r) {
        std::fill_n(out->radius[r], grid.cols, -inf);
        std::fill_n(out->grey[r], grid.cols, 0.0f);
      }
      // A triangle rasterises rows ceil(lo)..floor(hi): a run reaching grid
      // rows [lo, hi] has cells in the band only if hi >= row0 and lo <= row1 - 1.
      const float band_lo = static_cast<float>(row0), band_hi = static_cast<float>(row1 - 1);
      const auto misses = [&](const cv::Vec2f& r) { return r[1] < band_lo || r[0] > band_hi; };
      for (int y = 0; y + 1 < h; ++y) {
        const cv::Vec2f* rr = out->run_rows[y];
        if (misses(rr[runs])) continue;
        const uint8_t* q = out->quad[y];
        const cv::Vec4f* o0 = proj[y];
        const cv::Vec4f* o1 = proj[y + 1];
        for (int k = 0; k < runs; ++k) {
          if (misses(rr[k])) continue;
          for (int x = k * kRun; x < std::min(w - 1, (k + 1) * kRun); ++x) {
            if (!q[x]) continue;
            // The mesh's split (pipeline/mesh/grid_mesh.h): (tl, bl, tr), (tr, bl, br).
            Raster(o0[x], o1[x], o0[x + 1], row0, row1, out);
            Raster(o0[x + 1], o1[x], o1[x + 1], row0, row1, out);
          }
        }
      }
      for (int r = row0; r < row1; ++r) {
        float* rad = out->radius[r];
        uint8_t* ok = out->valid[r];
        for (int c = 0; c < grid.cols; ++c) {
          const bool covered = rad[c] > -inf;  // radii are finite where a triangle wrote them
          ok[c] = covered ? 255 : 0;
          rad[c] = covered ? rad[c] : nan;
        }
      }
    }
  });
}

bool SampleCylinder(const CylinderImage& image, double col, double row, double* radius, double* grey) {
  const int c = static_cast<int>(std::floor(col)), r = static_cast<int>(std::floor(row));
  const double fx = col - c, fy = row - r;
  // The next column (row) only when it has weight: on a cell's own column
  // (row) the sample is that cell's.
  const int c1 = fx > 0 ? c + 1 : c, r1 = fy > 0 ? r + 1 : r;
  if (c < 0 || r < 0 || c1 >= image.radius.cols || r1 >= image.radius.rows) return false;
  if (!(image.valid(r, c) && image.valid(r, c1) && image.valid(r1, c) && image.valid(r1, c1))) return false;
  const auto lerp = [&](const cv::Mat1f& m) {
    return (1 - fy) * ((1 - fx) * m(r, c) + fx * m(r, c1)) + fy * ((1 - fx) * m(r1, c) + fx * m(r1, c1));
  };
  *radius = lerp(image.radius);
  *grey = lerp(image.grey);
  return true;
}

}  // namespace articula::reg
