#include "pipeline/mesh/grid_mesh.h"

#include <algorithm>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace articula::mesh {

bool GridMeshOptions::IsValid(std::string* error) const {
  if (!(max_depth_jump_mm > 0)) {
    if (error) *error = "mesh: max_depth_jump_mm must be positive";
    return false;
  }
  return true;
}

namespace {

inline bool CellOk(const cv::Vec3f& a, const cv::Vec3f& b, const cv::Vec3f& c, const cv::Vec3f& d, float jump) {
  const float lo = std::min(std::min(a[2], b[2]), std::min(c[2], d[2]));
  const float hi = std::max(std::max(a[2], b[2]), std::max(c[2], d[2]));
  return hi - lo <= jump;
}

}  // namespace

void BuildGridMesh(const DepthField& depth, const GridMeshOptions& options, Mesh* mesh) {
  const int w = depth.width(), h = depth.height();
  const float jump = static_cast<float>(options.max_depth_jump_mm);
  // Pass 1: per row, the number of vertices and of faces starting there.
  std::vector<int64_t> row_vertices(h + 1, 0), row_faces(h + 1, 0);
  tbb::parallel_for(tbb::blocked_range<int>(0, h), [&](const tbb::blocked_range<int>& rows) {
    for (int y = rows.begin(); y != rows.end(); ++y) {
      const uint8_t* v0 = depth.valid.ptr<uint8_t>(y);
      int64_t nv = 0, nf = 0;
      for (int x = 0; x < w; ++x) nv += v0[x] != 0;
      if (y + 1 < h) {
        const uint8_t* v1 = depth.valid.ptr<uint8_t>(y + 1);
        const cv::Vec3f* p0 = depth.points_mm.ptr<cv::Vec3f>(y);
        const cv::Vec3f* p1 = depth.points_mm.ptr<cv::Vec3f>(y + 1);
        for (int x = 0; x + 1 < w; ++x)
          nf += (v0[x] && v0[x + 1] && v1[x] && v1[x + 1] && CellOk(p0[x], p0[x + 1], p1[x], p1[x + 1], jump)) ? 2 : 0;
      }
      row_vertices[y + 1] = nv;
      row_faces[y + 1] = nf;
    }
  });
  for (int y = 0; y < h; ++y) {
    row_vertices[y + 1] += row_vertices[y];
    row_faces[y + 1] += row_faces[y];
  }
  mesh->vertices_mm.resize(row_vertices[h], 3);
  mesh->grey.resize(row_vertices[h]);
  mesh->faces.resize(row_faces[h], 3);

  // Pass 2: vertices with their indices per pixel (-1 where invalid)...
  cv::Mat1i index(h, w);
  tbb::parallel_for(tbb::blocked_range<int>(0, h), [&](const tbb::blocked_range<int>& rows) {
    for (int y = rows.begin(); y != rows.end(); ++y) {
      const uint8_t* v = depth.valid.ptr<uint8_t>(y);
      const cv::Vec3f* p = depth.points_mm.ptr<cv::Vec3f>(y);
      const uint8_t* g = depth.texture.ptr<uint8_t>(y);
      int* idx = index.ptr<int>(y);
      int64_t next = row_vertices[y];
      for (int x = 0; x < w; ++x) {
        if (!v[x]) {
          idx[x] = -1;
          continue;
        }
        mesh->vertices_mm(next, 0) = p[x][0];
        mesh->vertices_mm(next, 1) = p[x][1];
        mesh->vertices_mm(next, 2) = p[x][2];
        mesh->grey[next] = g[x];
        idx[x] = static_cast<int>(next++);
      }
    }
  });
  // ...then the faces, in the order pass 1 counted them.
  tbb::parallel_for(tbb::blocked_range<int>(0, std::max(h - 1, 0)), [&](const tbb::blocked_range<int>& rows) {
    for (int y = rows.begin(); y != rows.end(); ++y) {
      const int* i0 = index.ptr<int>(y);
      const int* i1 = index.ptr<int>(y + 1);
      const cv::Vec3f* p0 = depth.points_mm.ptr<cv::Vec3f>(y);
      const cv::Vec3f* p1 = depth.points_mm.ptr<cv::Vec3f>(y + 1);
      int64_t f = row_faces[y];
      for (int x = 0; x + 1 < w; ++x) {
        const int tl = i0[x], tr = i0[x + 1], bl = i1[x], br = i1[x + 1];
        if (tl < 0 || tr < 0 || bl < 0 || br < 0 || !CellOk(p0[x], p0[x + 1], p1[x], p1[x + 1], jump)) continue;
        mesh->faces.row(f++) << tl, bl, tr;
        mesh->faces.row(f++) << tr, bl, br;
      }
    }
  });
}

}  // namespace articula::mesh
