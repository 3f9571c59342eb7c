#include "pipeline/mesh/grid_mesh.h"

#include <algorithm>
#include <cstring>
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

// Whether the cell with top-left pixel x between rows p0/v0 and p1/v1 is meshed.
// Branch-free, so the counting pass vectorises.
inline bool CellOk(const uint8_t* v0, const uint8_t* v1, const cv::Vec3f* p0, const cv::Vec3f* p1, int x, float jump) {
  const float a = p0[x][2], b = p0[x + 1][2], c = p1[x][2], d = p1[x + 1][2];
  const float lo = std::min(std::min(a, b), std::min(c, d));
  const float hi = std::max(std::max(a, b), std::max(c, d));
  return ((v0[x] & v0[x + 1] & v1[x] & v1[x + 1]) != 0) & (hi - lo <= jump);
}

}  // namespace

void BuildGridMesh(const DepthField& depth, const GridMeshOptions& options, Mesh* mesh) {
  GridMeshScratch scratch;
  BuildGridMesh(depth, options, mesh, &scratch);
}

void BuildGridMesh(const DepthField& depth, const GridMeshOptions& options, Mesh* mesh, GridMeshScratch* scratch) {
  const int w = depth.width(), h = depth.height();
  const float jump = static_cast<float>(options.max_depth_jump_mm);
  // Pass 1: per row, the number of vertices and of faces whose cell starts there.
  std::vector<int64_t>& row_vertices = scratch->row_vertices;
  std::vector<int64_t>& row_faces = scratch->row_faces;
  row_vertices.assign(static_cast<size_t>(h) + 1, 0);
  row_faces.assign(static_cast<size_t>(h) + 1, 0);
  tbb::parallel_for(tbb::blocked_range<int>(0, h), [&](const tbb::blocked_range<int>& rows) {
    for (int y = rows.begin(); y != rows.end(); ++y) {
      const uint8_t* v0 = depth.valid.ptr<uint8_t>(y);
      int64_t nv = 0, nf = 0;
      for (int x = 0; x < w; ++x) nv += v0[x] != 0;
      if (y + 1 < h) {
        const uint8_t* v1 = depth.valid.ptr<uint8_t>(y + 1);
        const cv::Vec3f* p0 = depth.points_mm.ptr<cv::Vec3f>(y);
        const cv::Vec3f* p1 = depth.points_mm.ptr<cv::Vec3f>(y + 1);
        for (int x = 0; x + 1 < w; ++x) nf += CellOk(v0, v1, p0, p1, x, jump) ? 2 : 0;
      }
      row_vertices[y + 1] = nv;
      row_faces[y + 1] = nf;
    }
  });
  for (int y = 0; y < h; ++y) {
    row_vertices[y + 1] += row_vertices[y];
    row_faces[y + 1] += row_faces[y];
  }
  mesh->vertices_mm.resize(row_vertices[h]);
  mesh->grey.resize(row_vertices[h]);
  mesh->faces.resize(row_faces[h]);

  // Pass 2, one sweep per row: its vertices and the faces of its cells. The
  // vertex index of a pixel is its row's first index plus the valid pixels
  // before it, so faces need no pixel -> vertex map.
  tbb::parallel_for(tbb::blocked_range<int>(0, h), [&](const tbb::blocked_range<int>& rows) {
    for (int y = rows.begin(); y != rows.end(); ++y) {
      const uint8_t* v0 = depth.valid.ptr<uint8_t>(y);
      const cv::Vec3f* p0 = depth.points_mm.ptr<cv::Vec3f>(y);
      const uint8_t* g = depth.texture.ptr<uint8_t>(y);
      Eigen::Vector3f* out_v = mesh->vertices_mm.data();
      uint8_t* out_g = mesh->grey.data();
      int next = static_cast<int>(row_vertices[y]);
      for (int x = 0; x < w; ++x) {
        if (!v0[x]) continue;
        std::memcpy(out_v[next].data(), &p0[x][0], sizeof(Eigen::Vector3f));
        out_g[next] = g[x];
        ++next;
      }
      if (y + 1 >= h) continue;
      const uint8_t* v1 = depth.valid.ptr<uint8_t>(y + 1);
      const cv::Vec3f* p1 = depth.points_mm.ptr<cv::Vec3f>(y + 1);
      Eigen::Vector3i* f = mesh->faces.data() + row_faces[y];
      int top = static_cast<int>(row_vertices[y]), bottom = static_cast<int>(row_vertices[y + 1]);
      for (int x = 0; x + 1 < w; ++x) {
        // top / bottom: indices of pixels (x, y) and (x, y + 1) if valid.
        if (CellOk(v0, v1, p0, p1, x, jump)) {
          const int tl = top, tr = top + 1, bl = bottom, br = bottom + 1;
          *f++ = Eigen::Vector3i(tl, bl, tr);
          *f++ = Eigen::Vector3i(tr, bl, br);
        }
        top += v0[x] != 0;
        bottom += v1[x] != 0;
      }
    }
  });
}

}  // namespace articula::mesh
