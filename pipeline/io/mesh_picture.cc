#include "pipeline/io/mesh_picture.h"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

namespace articula::io {

namespace {

constexpr float kAmbient = 0.12f;  // as the surface picture: faces turned from the light stay readable
const cv::Vec3f kSkin(160, 185, 230);
const cv::Vec3b kCaptionInk(225, 225, 225);

bool Finite(const cv::Vec3f& p) { return std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]); }

// The box's mapping to pixels: u = u0 + x * scale, v = v0 + y * scale, with pixel (c, r) centred at
// (c + 0.5, r + 0.5).
struct Projection {
  double scale = 1, u0 = 0, v0 = 0;
};

}  // namespace

cv::Rect2d MeshBox(const std::vector<cv::Vec3f>& vertices) {
  double x0 = std::numeric_limits<double>::infinity(), y0 = x0, x1 = -x0, y1 = -x0;
  for (const cv::Vec3f& v : vertices) {
    if (!Finite(v)) continue;
    x0 = std::min<double>(x0, v[0]), x1 = std::max<double>(x1, v[0]);
    y0 = std::min<double>(y0, v[1]), y1 = std::max<double>(y1, v[1]);
  }
  if (!(x1 >= x0)) return cv::Rect2d(0, 0, -1, -1);
  return cv::Rect2d(x0, y0, x1 - x0, y1 - y0);
}

namespace {

bool Fit(const std::vector<cv::Vec3f>& vertices, const MeshView& view, Projection* p) {
  cv::Rect2d box = view.box_mm;
  if (!(box.width > 0 && box.height > 0)) {
    box = MeshBox(vertices);
    if (!(box.width >= 0)) return false;  // no finite vertex
  }
  // A mesh that is a line or a point in x, y is fitted along the dimension it has, or shown at 1 px/mm.
  const double sx = box.width > 0 ? view.width * (1 - 2 * view.margin) / box.width : HUGE_VAL;
  const double sy = box.height > 0 ? view.height * (1 - 2 * view.margin) / box.height : HUGE_VAL;
  p->scale = std::min(sx, sy);
  if (!std::isfinite(p->scale)) p->scale = 1;
  p->u0 = view.width / 2.0 - (box.x + box.width / 2) * p->scale;
  p->v0 = view.height / 2.0 - (box.y + box.height / 2) * p->scale;
  return true;
}

}  // namespace

bool MeshView::IsValid(std::string* error) const {
  auto fail = [&](const std::string& e) {
    if (error) *error = "MeshView: " + e;
    return false;
  };
  if (width < 1 || height < 1) return fail("width and height must be positive (got " + std::to_string(width) + "x" +
                                           std::to_string(height) + ")");
  if (!(margin >= 0 && margin < 0.5)) return fail("margin must be in [0, 0.5) (got " + std::to_string(margin) + ")");
  if (!(std::isfinite(box_mm.x) && std::isfinite(box_mm.y) && std::isfinite(box_mm.width) &&
        std::isfinite(box_mm.height)))
    return fail("box_mm must be finite");
  if (!(cv::norm(light) > 0) || !std::isfinite(cv::norm(light)))
    return fail("light must be a finite non-zero direction");
  return true;
}

cv::Mat3b RenderMesh(const std::vector<cv::Vec3f>& vertices, const std::vector<uint32_t>& faces,
                     const MeshView& view, const std::vector<cv::Vec3b>& colour) {
  std::string error;
  if (!view.IsValid(&error)) throw std::invalid_argument("RenderMesh: " + error);
  if (faces.size() % 3 != 0)
    throw std::invalid_argument("RenderMesh: faces holds " + std::to_string(faces.size()) +
                                " indices, expected a multiple of 3");
  for (size_t i = 0; i < faces.size(); ++i)
    if (faces[i] >= vertices.size())
      throw std::invalid_argument("RenderMesh: faces[" + std::to_string(i) + "] = " + std::to_string(faces[i]) +
                                  ", expected below the vertex count " + std::to_string(vertices.size()));
  if (!colour.empty() && colour.size() != vertices.size())
    throw std::invalid_argument("RenderMesh: colour holds " + std::to_string(colour.size()) +
                                " entries, expected one per vertex (" + std::to_string(vertices.size()) + ")");

  const int w = view.width, h = view.height;
  cv::Mat3b out(h, w, kMeshBackground);
  Projection proj;
  if (!Fit(vertices, view, &proj)) return out;

  // Per vertex: pixel position; normal, the sum of its faces' cross products (area weighted).
  const size_t nv = vertices.size(), nf = faces.size() / 3;
  std::vector<cv::Vec2d> px(nv);
  for (size_t i = 0; i < nv; ++i)
    px[i] = {proj.u0 + vertices[i][0] * proj.scale, proj.v0 + vertices[i][1] * proj.scale};
  std::vector<cv::Vec3f> normal(nv, cv::Vec3f(0, 0, 0));
  // Per face: its unit normal turned toward the viewer (-z), and whether that turned it: the vertex
  // normals of a face seen from behind are turned with it (two-sided shading, either winding).
  std::vector<cv::Vec3f> face_normal(nf);
  std::vector<uint8_t> drawn(nf), turned(nf);
  for (size_t f = 0; f < nf; ++f) {
    const uint32_t a = faces[3 * f], b = faces[3 * f + 1], c = faces[3 * f + 2];
    if (!Finite(vertices[a]) || !Finite(vertices[b]) || !Finite(vertices[c])) continue;
    const cv::Vec3f n = (vertices[b] - vertices[a]).cross(vertices[c] - vertices[a]);
    normal[a] += n, normal[b] += n, normal[c] += n;
    const float len = static_cast<float>(cv::norm(n));
    if (!(len > 0)) continue;  // degenerate: no area to draw
    drawn[f] = 1;
    turned[f] = n[2] > 0;
    face_normal[f] = (turned[f] ? -n : n) / len;
  }

  // Z-buffer pass: per pixel the nearest face and its barycentric coordinates at the pixel centre.
  // Shading waits for the second pass, so overdrawn pixels cost no shading.
  cv::Mat1f depth(h, w, std::numeric_limits<float>::infinity());
  cv::Mat1i face_at(h, w, -1);
  cv::Mat2f bary(h, w);
  constexpr double kEdge = -1e-9;  // pixel centres on a shared edge belong to both faces: no cracks
  for (size_t f = 0; f < nf; ++f) {
    if (!drawn[f]) continue;
    const uint32_t ia = faces[3 * f], ib = faces[3 * f + 1], ic = faces[3 * f + 2];
    const cv::Vec2d pa = px[ia], pb = px[ib], pc = px[ic];
    const double area = (pb[0] - pa[0]) * (pc[1] - pa[1]) - (pb[1] - pa[1]) * (pc[0] - pa[0]);
    if (std::abs(area) < 1e-12) continue;  // edge-on: no pixel inside
    const int c0 = std::max(0, static_cast<int>(std::ceil(std::min({pa[0], pb[0], pc[0]}) - 0.5)));
    const int c1 = std::min(w - 1, static_cast<int>(std::floor(std::max({pa[0], pb[0], pc[0]}) - 0.5)));
    const int r0 = std::max(0, static_cast<int>(std::ceil(std::min({pa[1], pb[1], pc[1]}) - 0.5)));
    const int r1 = std::min(h - 1, static_cast<int>(std::floor(std::max({pa[1], pb[1], pc[1]}) - 0.5)));
    if (c0 > c1 || r0 > r1) continue;
    // Barycentric coordinates of b and c are affine in the pixel position: value at (c0, r0), steps.
    const double inv = 1 / area;
    const double b_du = (pc[1] - pa[1]) * inv, b_dv = -(pc[0] - pa[0]) * inv;
    const double c_du = -(pb[1] - pa[1]) * inv, c_dv = (pb[0] - pa[0]) * inv;
    const double u_start = c0 + 0.5 - pa[0], v_start = r0 + 0.5 - pa[1];
    const float za = vertices[ia][2], zb = vertices[ib][2], zc = vertices[ic][2];
    for (int r = r0; r <= r1; ++r) {
      const double dv = v_start + (r - r0);
      double beta = b_du * u_start + b_dv * dv, gamma = c_du * u_start + c_dv * dv;
      float* zrow = depth[r];
      int* frow = face_at[r];
      cv::Vec2f* brow = bary[r];
      for (int col = c0; col <= c1; ++col, beta += b_du, gamma += c_du) {
        if (beta < kEdge || gamma < kEdge || 1 - beta - gamma < kEdge) continue;
        const float z = static_cast<float>(za + beta * (zb - za) + gamma * (zc - za));
        if (!(z < zrow[col])) continue;
        zrow[col] = z;
        frow[col] = static_cast<int>(f);
        brow[col] = cv::Vec2f(static_cast<float>(beta), static_cast<float>(gamma));
      }
    }
  }

  // Shading pass: the interpolated vertex normal (the face's where they cancel) against the light.
  const cv::Vec3f light = cv::normalize(cv::Vec3f(view.light));
  for (int r = 0; r < h; ++r) {
    const int* frow = face_at[r];
    const cv::Vec2f* brow = bary[r];
    cv::Vec3b* orow = out[r];
    for (int col = 0; col < w; ++col) {
      const int f = frow[col];
      if (f < 0) continue;
      const uint32_t ia = faces[3 * f], ib = faces[3 * f + 1], ic = faces[3 * f + 2];
      const float beta = brow[col][0], gamma = brow[col][1], alpha = 1 - beta - gamma;
      cv::Vec3f n = alpha * normal[ia] + beta * normal[ib] + gamma * normal[ic];
      float len = static_cast<float>(cv::norm(n));
      if (len > 1e-12f) {
        n *= (turned[f] ? -1.0f : 1.0f) / len;
      } else {
        n = face_normal[f];
      }
      const float shade = kAmbient + (1 - kAmbient) * std::max(0.0f, n.dot(light));
      const cv::Vec3f tint = colour.empty() ? kSkin
                                            : alpha * cv::Vec3f(colour[ia]) + beta * cv::Vec3f(colour[ib]) +
                                                  gamma * cv::Vec3f(colour[ic]);
      orow[col] = cv::Vec3b(cv::saturate_cast<uint8_t>(tint[0] * shade), cv::saturate_cast<uint8_t>(tint[1] * shade),
                            cv::saturate_cast<uint8_t>(tint[2] * shade));
    }
  }
  return out;
}

std::vector<cv::Vec3b> ColourRamp(const std::vector<float>& values, float lo, float hi) {
  // Blue, cyan, yellow, red at equal spacing (BGR); linear between.
  static const cv::Vec3f kStops[] = {{190, 70, 30}, {210, 200, 60}, {60, 220, 240}, {40, 40, 210}};
  constexpr int kLast = static_cast<int>(std::size(kStops)) - 1;
  std::vector<cv::Vec3b> out(values.size());
  for (size_t i = 0; i < values.size(); ++i) {
    const float v = values[i];
    if (std::isnan(v)) {
      out[i] = cv::Vec3b(128, 128, 128);
      continue;
    }
    const float t = hi > lo ? std::clamp((v - lo) / (hi - lo), 0.0f, 1.0f) : 0.0f;
    const float s = t * kLast;
    const int k = std::min(static_cast<int>(s), kLast - 1);
    const cv::Vec3f c = kStops[k] + (s - k) * (kStops[k + 1] - kStops[k]);
    out[i] = cv::Vec3b(cv::saturate_cast<uint8_t>(c[0]), cv::saturate_cast<uint8_t>(c[1]),
                       cv::saturate_cast<uint8_t>(c[2]));
  }
  return out;
}

cv::Mat3b Gallery(const std::vector<cv::Mat3b>& tiles, const std::vector<std::string>& captions, int columns) {
  if (columns < 1) throw std::invalid_argument("Gallery: columns = " + std::to_string(columns) + ", expected >= 1");
  if (!captions.empty() && captions.size() != tiles.size())
    throw std::invalid_argument("Gallery: " + std::to_string(captions.size()) + " captions for " +
                                std::to_string(tiles.size()) + " tiles, expected one per tile or none");
  if (tiles.empty()) return {};
  int cell_w = 0, cell_h = 0;
  for (const cv::Mat3b& t : tiles) cell_w = std::max(cell_w, t.cols), cell_h = std::max(cell_h, t.rows);
  const int n = static_cast<int>(tiles.size());
  const int cols = std::min(columns, n), rows = (n + cols - 1) / cols;
  const int pitch = cell_h + kGalleryCaptionPx;
  cv::Mat3b out(rows * pitch, cols * cell_w, kMeshBackground);
  for (int i = 0; i < n; ++i) {
    const int x = (i % cols) * cell_w, y = (i / cols) * pitch;
    const cv::Mat3b& t = tiles[i];
    if (!t.empty()) t.copyTo(out(cv::Rect(x + (cell_w - t.cols) / 2, y, t.cols, t.rows)));
    if (captions.empty() || captions[i].empty()) continue;
    // Long captions shrink to fit their cell.
    double scale = 0.5;
    int base = 0;
    cv::Size size = cv::getTextSize(captions[i], cv::FONT_HERSHEY_SIMPLEX, scale, 1, &base);
    if (size.width > cell_w - 8) {
      scale *= (cell_w - 8.0) / size.width;
      size = cv::getTextSize(captions[i], cv::FONT_HERSHEY_SIMPLEX, scale, 1, &base);
    }
    cv::putText(out, captions[i], {x + (cell_w - size.width) / 2, y + cell_h + (kGalleryCaptionPx + size.height) / 2},
                cv::FONT_HERSHEY_SIMPLEX, scale, kCaptionInk, 1, cv::LINE_AA);
  }
  return out;
}

}  // namespace articula::io
