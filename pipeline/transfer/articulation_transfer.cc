#include "pipeline/transfer/articulation_transfer.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <limits>

#include <Eigen/Cholesky>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include "pipeline/transfer/point_index.h"

namespace articula::transfer {

bool TransferOptions::IsValid(std::string* error) const {
  if (!(reach_mm > 0) || !(fill_screen > 0) || neutral_phones.empty()) {
    *error = "transfer: reach and fill_screen > 0 and at least one neutral phone expected";
    return false;
  }
  if (!frame.IsValid(error) || !fit.IsValid(error)) return false;
  return true;
}

namespace {

// The point of triangle abc nearest p, as barycentric weights (Ericson,
// Real-Time Collision Detection, 5.1.5).
Eigen::Vector3f Barycentric(const Eigen::Vector3f& p, const Eigen::Vector3f& a, const Eigen::Vector3f& b,
                            const Eigen::Vector3f& c) {
  const Eigen::Vector3f ab = b - a, ac = c - a, ap = p - a;
  const float d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return {1, 0, 0};
  const Eigen::Vector3f bp = p - b;
  const float d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return {0, 1, 0};
  const float vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const float v = d1 / (d1 - d3);
    return {1 - v, v, 0};
  }
  const Eigen::Vector3f cp = p - c;
  const float d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return {0, 0, 1};
  const float vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const float w = d2 / (d2 - d6);
    return {1 - w, 0, w};
  }
  const float va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const float w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return {0, 1 - w, w};
  }
  const float denom = 1 / (va + vb + vc);
  const float v = vb * denom, w = vc * denom;
  return {1 - v - w, v, w};
}

Eigen::Vector3f At(const Eigen::VectorXf& shape, uint32_t v) { return shape.segment<3>(3 * static_cast<Eigen::Index>(v)); }

// Per vertex its connected surface's number (0, 1, ...; union-find over the
// triangles' edges).
std::vector<int> ConnectedComponents(const Mesh& mesh) {
  std::vector<int> parent(mesh.vertices_mm.size());
  for (size_t i = 0; i < parent.size(); ++i) parent[i] = static_cast<int>(i);
  const auto root = [&](int v) {
    while (parent[static_cast<size_t>(v)] != v) v = parent[static_cast<size_t>(v)] = parent[static_cast<size_t>(parent[static_cast<size_t>(v)])];
    return v;
  };
  for (const Eigen::Vector3i& f : mesh.faces)
    for (int c = 1; c < 3; ++c) parent[static_cast<size_t>(root(f[c]))] = root(f[0]);
  std::vector<int> number(parent.size(), -1), out(parent.size());
  int parts = 0;
  for (size_t i = 0; i < parent.size(); ++i) {
    int& k = number[static_cast<size_t>(root(static_cast<int>(i)))];
    if (k < 0) k = parts++;
    out[i] = k;
  }
  return out;
}

// The lip line ended at given mouth corners: columns beyond them dropped,
// columns up to them carried linearly from the line's end to the corner's
// height. A corner far above or below the line's end contradicts it.
Status EndLipLineAtCorners(const Eigen::Vector3f& left, const Eigen::Vector3f& right, const std::string& name,
                           float max_off_mm, LipLine* line) {
  if (line->empty()) return Status::Ok();
  const int first = std::max(0, line->Column(left.x())), last = std::min(static_cast<int>(line->y.size()) - 1, line->Column(right.x()));
  if (first >= last) return Status::Error(name + ": landmarks mouth_corners are in one column of the lip line");
  for (const Eigen::Vector3f* corner : {&left, &right}) {
    const int c = std::clamp(line->Column(corner->x()), line->first, line->last);
    const float off = corner->y() - line->y[static_cast<size_t>(c)];
    if (std::abs(off) > max_off_mm) {
      char buf[160];
      std::snprintf(buf, sizeof buf, ": landmark mouth corner (%.1f, %.1f) mm is %.1f mm %s the lip line found on the mesh",
                    corner->x(), corner->y(), std::abs(off), off > 0 ? "below" : "above");
      return Status::Error(name + buf);
    }
  }
  std::vector<float> y(line->y.size(), std::numeric_limits<float>::quiet_NaN());
  const int known_first = line->first, known_last = line->last;
  for (int c = first; c <= last; ++c) {
    if (c >= known_first && c <= known_last && !std::isnan(line->y[static_cast<size_t>(c)])) {
      y[static_cast<size_t>(c)] = line->y[static_cast<size_t>(c)];
      continue;
    }
    const bool before = c < known_first;
    const int end = before ? known_first : known_last;
    const Eigen::Vector3f& corner = before ? left : right;
    const float t = (line->ColumnX(c) - line->ColumnX(end)) / (corner.x() - line->ColumnX(end));
    y[static_cast<size_t>(c)] = line->y[static_cast<size_t>(end)] + std::clamp(t, 0.0f, 1.0f) * (corner.y() - line->y[static_cast<size_t>(end)]);
  }
  line->y = y;
  line->first = first;
  line->last = last;
  return Status::Ok();
}

// The landmarks the transfer used, in the target's own coordinates: the nose
// tip, and the lip line's ends as the mouth's corners (the vertex nearest
// each end seen from the front, within 50 mm of the nose tip's depth).
FaceLandmarks FoundLandmarks(const Mesh& target_head, const FaceFrame& frame, const LipLine& line) {
  FaceLandmarks out;
  out.nose_tip = frame.ToTarget(frame.nose_tip_head);
  if (line.empty()) return out;
  for (int c : {line.first, line.last}) {
    const float x = line.ColumnX(c) + (c == line.first ? -0.5f : 0.5f) * LipLine::kBinMm;
    const float y = line.y[static_cast<size_t>(c)];
    const Eigen::Vector3f* best = nullptr;
    float best_d = std::numeric_limits<float>::infinity();
    for (const Eigen::Vector3f& v : target_head.vertices_mm) {
      const float d = std::hypot(v.x() - x, v.y() - y);
      if (d < best_d && v.z() - frame.nose_tip_head.z() < 50) {  // the face's front, not the head's back
        best_d = d;
        best = &v;
      }
    }
    if (best != nullptr) out.mouth_corners.push_back(frame.ToTarget(*best));
  }
  if (out.mouth_corners.size() != 2) out.mouth_corners.clear();
  return out;
}

}  // namespace

Expected<TransferResult> TransferSpace(const model::VisemeSpace& source, const Mesh& target, const std::string& name,
                                       const TransferOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) return Status::Error(error);
  if (source.faces.empty() || source.clusters.empty())
    return Status::Error("the viseme space has no faces or no phone clusters to transfer");
  TransferResult out;
  auto frame = FindFaceFrame(target, name, options.frame);
  if (!frame) return frame.status();
  out.frame = *frame;
  Mesh target_head = target;
  for (Eigen::Vector3f& v : target_head.vertices_mm) v = out.frame.ToHead(v);
  FaceLandmarks given;  // in head coordinates
  if (options.landmarks.nose_tip) given.nose_tip = out.frame.ToHead(*options.landmarks.nose_tip);
  if (options.landmarks.chin) given.chin = out.frame.ToHead(*options.landmarks.chin);
  for (const Eigen::Vector3f& c : options.landmarks.mouth_corners) given.mouth_corners.push_back(out.frame.ToHead(c));
  std::sort(given.mouth_corners.begin(), given.mouth_corners.end(),
            [](const Eigen::Vector3f& a, const Eigen::Vector3f& b) { return a.x() < b.x(); });
  if (Status s = CheckLandmarks(target_head, given, name, options.landmark_check); !s) return s;
  if (given.nose_tip) out.frame.nose_tip_head = *given.nose_tip;

  // The source face: the face at rest (silence's core), or without a
  // silence cluster the closures' cores (lips together); and the opening
  // (the widest-open core).
  const Eigen::Index k = source.components();
  Eigen::VectorXd neutral = Eigen::VectorXd::Zero(k);
  int n_neutral = 0;
  const model::PhoneCluster* open = nullptr;
  for (const std::vector<std::string>& phones : {options.neutral_phones, std::vector<std::string>{"P", "B", "M"}}) {
    for (const model::PhoneCluster& c : source.clusters)
      if (std::find(phones.begin(), phones.end(), c.phone) != phones.end() && c.core_mean.size() == k) {
        neutral += c.core_mean;
        ++n_neutral;
      }
    if (n_neutral > 0) break;
  }
  for (const model::PhoneCluster& c : source.clusters)
    if (c.core_mean.size() == k && (open == nullptr || c.core_aperture_mean_mm > open->core_aperture_mean_mm)) open = &c;
  if (n_neutral == 0 || open == nullptr)
    return Status::Error("the viseme space has no silence and no /p b m/ cluster to take the neutral face from");
  out.neutral = (neutral / n_neutral).cast<float>();
  const Eigen::VectorXf open_shape = model::Reconstruct(source.shape, open->core_mean.cast<float>());
  const size_t m = source.vertices.size();
  Mesh source_mesh;
  for (size_t f = 0; f + 2 < source.faces.size(); f += 3)
    source_mesh.faces.emplace_back(static_cast<int>(source.faces[f]), static_cast<int>(source.faces[f + 1]),
                                   static_cast<int>(source.faces[f + 2]));
  Eigen::VectorXf neutral_shape;
  // Fitted twice: from the face at rest, then from the target's own
  // pose in the space (its fitted shape projected, a ridge in standard
  // deviations), so the jaw and lips of the face fitted are the target's.
  for (int pass = 0; pass < 2; ++pass) {
    neutral_shape = model::Reconstruct(source.shape, out.neutral);
    source_mesh.vertices_mm.clear();
    for (size_t i = 0; i < m; ++i) source_mesh.vertices_mm.push_back(At(neutral_shape, static_cast<uint32_t>(i)));
    FaceFrameOptions head_frame;
    head_frame.units = "mm";
    head_frame.up = "-y";
    head_frame.facing = "-z";
    auto source_frame = FindFaceFrame(source_mesh, "the viseme space's face", head_frame);
    if (!source_frame) return source_frame.status();
    auto fit = FitSurface(source_mesh, target_head, source_frame->nose_tip_head, out.frame.nose_tip_head, options.fit);
    if (!fit) return fit.status();
    out.fit = std::move(*fit);
    if (pass == 1 || !options.estimate_pose) break;
    // The fitted source, back in the source's frame, projected: weighted ridge.
    const Similarity& sim = out.fit.similarity;
    Eigen::VectorXd x(3 * static_cast<Eigen::Index>(m));
    for (size_t i = 0; i < m; ++i)
      x.segment<3>(3 * static_cast<Eigen::Index>(i)) =
          sim.rotation.transpose() * (out.fit.fitted[i].cast<double>() - sim.translation) / sim.scale;
    const Eigen::MatrixXd c = source.shape.components.cast<double>();
    Eigen::VectorXd w2(3 * static_cast<Eigen::Index>(m));
    for (size_t i = 0; i < m; ++i) w2.segment<3>(3 * static_cast<Eigen::Index>(i)).setConstant(source.vertex_weights[i] * source.vertex_weights[i]);
    Eigen::MatrixXd normal = c.transpose() * w2.asDiagonal() * c;
    for (Eigen::Index j = 0; j < k; ++j) normal(j, j) += options.pose_ridge / std::max(source.shape.variance[j], 1e-12);
    const Eigen::VectorXd rhs = c.transpose() * (w2.asDiagonal() * (x - source.shape.mean.cast<double>()));
    const Eigen::VectorXd a = normal.ldlt().solve(rhs);
    out.neutral = a.cast<float>();
  }
  if (out.fit.plausible < 0.5)
    return Status::Error(name + ": no face-like shape: only " + std::to_string(static_cast<int>(100 * out.fit.plausible)) +
                         "% of the space's face found a surface on it after the fit (a face gives over 90%; "
                         "--landmarks or --up/--facing may help)");

  // The lip line: from the fitted source, then the target's own texture.
  const float cx = out.frame.nose_tip_head.x();
  std::vector<float> rise(m);  // each source vertex's vertical motion as the mouth opens (< 0: up)
  for (size_t i = 0; i < m; ++i)
    rise[i] = At(open_shape, static_cast<uint32_t>(i)).y() - At(neutral_shape, static_cast<uint32_t>(i)).y();
  out.lip_line = LipLineFromSource(out.fit.fitted, rise, cx);
  RefineLipLineOnTexture(target_head, options.lip_texture, &out.lip_line);
  if (given.mouth_corners.size() == 2) {
    if (Status s = EndLipLineAtCorners(given.mouth_corners[0], given.mouth_corners[1], name,
                                       options.landmark_check.corner_to_line_mm, &out.lip_line);
        !s)
      return s;
  }
  out.landmarks = FoundLandmarks(target_head, out.frame, out.lip_line);
  if (given.chin) out.landmarks.chin = out.frame.ToTarget(*given.chin);
  const auto side = [&](const Eigen::Vector3f& p) { return out.lip_line.Side(p); };

  // Each target vertex near the fitted source: the nearest point there (a
  // triangle and its weights, only its own side's corners across the lip
  // line) and the displacements of the mean and of every component.
  std::vector<std::vector<uint32_t>> faces_of(m);
  for (size_t f = 0; f < source_mesh.faces.size(); ++f)
    for (int c = 0; c < 3; ++c) faces_of[static_cast<size_t>(source_mesh.faces[f][c])].push_back(static_cast<uint32_t>(f));
  const PointIndex index(out.fit.fitted);
  const PointIndex target_index(target_head.vertices_mm);  // the face's component, mirror images, the lips
  std::vector<int> source_side(m);
  for (size_t i = 0; i < m; ++i) source_side[i] = side(out.fit.fitted[i]);
  const Eigen::Matrix3f rotation = out.fit.similarity.rotation.cast<float>();
  const size_t n = target_head.vertices_mm.size();
  const Eigen::Index cols = 3 * (k + 1) + 2;  // mean xyz, components xyz, weight, reach
  Eigen::MatrixXd values = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(n), cols);
  std::vector<bool> known(n, false);
  out.reach.assign(n, 0);
  out.upper_lip.assign(n, false);
  out.source_triangle.assign(n, -1);
  out.source_weights.assign(n, Eigen::Vector3f::Zero());
  out.mirrored_from_other_side.assign(n, false);
  out.not_face.assign(n, false);
  std::vector<int> target_side(n, -1);
  for (size_t j = 0; j < n; ++j) {
    const Eigen::Vector3f t = target_head.vertices_mm[j];
    target_side[j] = side(t);
    out.upper_lip[j] = target_side[j] == 1;
    float best = std::numeric_limits<float>::infinity();
    uint32_t tri = 0;
    Eigen::Vector3f bary;
    for (const PointIndex::Hit& h : index.Nearest(t, 3))
      for (uint32_t f : faces_of[h.index]) {
        const Eigen::Vector3i& fv = source_mesh.faces[f];
        Eigen::Vector3f b = Barycentric(t, out.fit.fitted[static_cast<size_t>(fv[0])],
                                        out.fit.fitted[static_cast<size_t>(fv[1])], out.fit.fitted[static_cast<size_t>(fv[2])]);
        if (target_side[j] >= 0) {  // across the lip line: only the corners on this vertex's side
          Eigen::Vector3f kept = b;
          for (int c = 0; c < 3; ++c)
            if (source_side[static_cast<size_t>(fv[c])] != target_side[j]) kept[c] = 0;
          if (kept.sum() <= 1e-6f) continue;
          b = kept / kept.sum();
        }
        const Eigen::Vector3f p = b[0] * out.fit.fitted[static_cast<size_t>(fv[0])] +
                                  b[1] * out.fit.fitted[static_cast<size_t>(fv[1])] +
                                  b[2] * out.fit.fitted[static_cast<size_t>(fv[2])];
        const float d = (p - t).norm();
        if (d < best) {
          best = d;
          tri = f;
          bary = b;
        }
      }
    if (!(best <= options.reach_mm)) continue;
    known[j] = true;
    out.source_triangle[j] = static_cast<int32_t>(tri);
    out.source_weights[j] = bary;
    const Eigen::Vector3i& fv = source_mesh.faces[tri];
    Eigen::Vector3f delta_mean = Eigen::Vector3f::Zero();
    for (int c = 0; c < 3; ++c) {
      const uint32_t v = static_cast<uint32_t>(fv[c]);
      delta_mean += bary[c] * (At(source.shape.mean, v) - At(neutral_shape, v));
      for (Eigen::Index q = 0; q < k; ++q)
        values.block<1, 3>(static_cast<Eigen::Index>(j), 3 * (q + 1)) +=
            (bary[c] * (rotation * source.shape.components.block<3, 1>(3 * static_cast<Eigen::Index>(v), q))).cast<double>().transpose();
      values(static_cast<Eigen::Index>(j), cols - 2) += bary[c] * source.vertex_weights[v];
    }
    values.block<1, 3>(static_cast<Eigen::Index>(j), 0) = (rotation * delta_mean).cast<double>().transpose();
    values(static_cast<Eigen::Index>(j), cols - 1) = 1;
  }
  // Only the face moves: the target's connected surface that holds the nose
  // tip, and any other that the source reaches over more than half its
  // vertices (a face modelled in pieces). Eyeballs, teeth, a tongue, the
  // back of a head modelled apart are left alone, even where the fitted
  // face passes near them.
  {
    const std::vector<int> component = ConnectedComponents(target);
    const int parts = component.empty() ? 0 : *std::max_element(component.begin(), component.end()) + 1;
    std::vector<int> size(static_cast<size_t>(parts), 0), reached(static_cast<size_t>(parts), 0);
    for (size_t j = 0; j < n; ++j) {
      ++size[static_cast<size_t>(component[j])];
      if (known[j]) ++reached[static_cast<size_t>(component[j])];
    }
    const int face = component[target_index.Nearest(out.frame.nose_tip_head).index];
    for (size_t j = 0; j < n; ++j) {
      const size_t c = static_cast<size_t>(component[j]);
      if (component[j] == face || 2 * reached[c] > size[c]) continue;
      out.not_face[j] = true;
      target_side[j] = -1;  // not cut either
      out.upper_lip[j] = false;
      known[j] = false;
      values.row(static_cast<Eigen::Index>(j)).setZero();
      out.source_triangle[j] = -1;
    }
  }
  // A face is nearly symmetric and so is its articulation: a vertex the
  // source does not reach takes its mirror image's (across the plane x =
  // the nose tip's), mirrored, when that one is reached (the source's
  // shadows and holes are mostly on one side).
  if (options.mirror) {
    const std::vector<bool> reached = known;
    for (size_t j = 0; j < n; ++j) {
      if (reached[j]) continue;
      const Eigen::Vector3f& t = target_head.vertices_mm[j];
      const Eigen::Vector3f mirror(2 * cx - t.x(), t.y(), t.z());
      const PointIndex::Hit h = target_index.Nearest(mirror);
      if (out.not_face[j] || !reached[h.index] || h.distance_sq > options.reach_mm * options.reach_mm) continue;
      if (target_side[j] != target_side[h.index]) continue;
      values.row(static_cast<Eigen::Index>(j)) = values.row(h.index);
      for (Eigen::Index q = 0; q <= k; ++q) values(static_cast<Eigen::Index>(j), 3 * q) *= -1;  // x flips
      known[j] = true;
      out.source_triangle[j] = out.source_triangle[h.index];
      out.source_weights[j] = out.source_weights[h.index];
      out.mirrored_from_other_side[j] = true;
      ++out.mirrored;
    }
  }
  // The rest, filled from their neighbours (holes in the source's face:
  // shadows, markers, the mouth's slit) and fading to nothing away from it
  // (eyes, the back of the head): (L + epsilon) u = 0 with the known
  // vertices fixed, the mesh cut along the lip line.
  {
    std::vector<int> unknown_index(n, -1);
    int n_unknown = 0;
    for (size_t j = 0; j < n; ++j)
      if (!known[j]) unknown_index[j] = n_unknown++;
    if (n_unknown > 0) {
      std::vector<std::pair<int, int>> edges;
      {
        std::vector<std::pair<int, int>> all;
        for (const Eigen::Vector3i& f : target.faces)
          for (int c = 0; c < 3; ++c) all.emplace_back(std::min(f[c], f[(c + 1) % 3]), std::max(f[c], f[(c + 1) % 3]));
        std::sort(all.begin(), all.end());
        all.erase(std::unique(all.begin(), all.end()), all.end());
        for (const auto& [a, b] : all) {
          const int sa = target_side[static_cast<size_t>(a)], sb = target_side[static_cast<size_t>(b)];
          if (sa >= 0 && sb >= 0 && sa != sb) continue;  // the lip line
          edges.emplace_back(a, b);
        }
      }
      const double epsilon = options.fill_screen;
      std::vector<Eigen::Triplet<double>> t;
      Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(n_unknown, cols);
      std::vector<double> degree(static_cast<size_t>(n_unknown), epsilon);
      for (const auto& [a, b] : edges) {
        const int ua = unknown_index[static_cast<size_t>(a)], ub = unknown_index[static_cast<size_t>(b)];
        if (ua >= 0) degree[static_cast<size_t>(ua)] += 1;
        if (ub >= 0) degree[static_cast<size_t>(ub)] += 1;
        if (ua >= 0 && ub >= 0) {
          t.emplace_back(ua, ub, -1);
          t.emplace_back(ub, ua, -1);
        } else if (ua >= 0) {
          rhs.row(ua) += values.row(b);
        } else if (ub >= 0) {
          rhs.row(ub) += values.row(a);
        }
      }
      for (int u = 0; u < n_unknown; ++u) t.emplace_back(u, u, degree[static_cast<size_t>(u)]);
      Eigen::SparseMatrix<double> A(n_unknown, n_unknown);
      A.setFromTriplets(t.begin(), t.end());
      Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(A);
      if (solver.info() != Eigen::Success) return Status::Error("transfer: the fill did not factorise");
      const Eigen::MatrixXd filled = solver.solve(rhs);
      for (size_t j = 0; j < n; ++j)
        if (unknown_index[j] >= 0) values.row(static_cast<Eigen::Index>(j)) = filled.row(unknown_index[j]);
    }
  }
  // The lip line cut: a triangle with corners on both sides goes with its
  // majority, and its other corners are replaced by copies that move with
  // that side (the mean of the majority corners it meets), so the lips part
  // along the target's own line. Copies follow the target's own vertices.
  Mesh cut = target_head;
  if (options.cut_lips) {
    std::map<std::pair<int, int>, int> copy_index;  // (vertex, side) -> its copy
    std::vector<Eigen::RowVectorXd> sums;
    std::vector<int> counts;
    for (Eigen::Vector3i& f : cut.faces) {
      int sides[3], upper = 0, lower = 0;
      for (int c = 0; c < 3; ++c) {
        sides[c] = target_side[static_cast<size_t>(f[c])];
        upper += sides[c] == 1 ? 1 : 0;
        lower += sides[c] == 0 ? 1 : 0;
      }
      if (upper == 0 || lower == 0) continue;
      const int side = upper >= lower ? 1 : 0;
      Eigen::RowVectorXd majority = Eigen::RowVectorXd::Zero(cols);
      int nm = 0;
      for (int c = 0; c < 3; ++c)
        if (sides[c] == side) {
          majority += values.row(f[c]);
          ++nm;
        }
      majority /= nm;
      for (int c = 0; c < 3; ++c) {
        if (sides[c] < 0 || sides[c] == side) continue;
        const auto [it, fresh] = copy_index.emplace(std::make_pair(f[c], side), static_cast<int>(out.copied_from.size()));
        if (fresh) {
          out.copied_from.push_back(static_cast<uint32_t>(f[c]));
          sums.push_back(Eigen::RowVectorXd::Zero(cols));
          counts.push_back(0);
        }
        sums[static_cast<size_t>(it->second)] += majority;
        ++counts[static_cast<size_t>(it->second)];
        f[c] = static_cast<int>(n) + it->second;
      }
    }
    const size_t copies = out.copied_from.size();
    values.conservativeResize(static_cast<Eigen::Index>(n + copies), cols);
    const bool grey = cut.grey.size() == n;
    for (size_t q = 0; q < copies; ++q) {
      values.row(static_cast<Eigen::Index>(n + q)) = sums[q] / counts[q];
      cut.vertices_mm.push_back(target_head.vertices_mm[out.copied_from[q]]);
      if (grey) cut.grey.push_back(cut.grey[out.copied_from[q]]);
      out.upper_lip.push_back(!out.upper_lip[out.copied_from[q]]);
    }
  }
  const size_t total = cut.vertices_mm.size();
  out.reach.resize(total, 0);
  Eigen::VectorXf mean(3 * static_cast<Eigen::Index>(total));
  Eigen::MatrixXf components(3 * static_cast<Eigen::Index>(total), k);
  std::vector<float> weights(total);
  for (size_t j = 0; j < total; ++j) {
    const Eigen::Index r = static_cast<Eigen::Index>(j);
    mean.segment<3>(3 * r) = cut.vertices_mm[j] + values.block<1, 3>(r, 0).transpose().cast<float>();
    for (Eigen::Index q = 0; q < k; ++q)
      components.block<3, 1>(3 * r, q) = values.block<1, 3>(r, 3 * (q + 1)).transpose().cast<float>();
    out.reach[j] = static_cast<float>(std::clamp(values(r, cols - 1), 0.0, 1.0));
    weights[j] = static_cast<float>(values(r, cols - 2)) + (1 - out.reach[j]) * 0.05f;
    if (j < n && known[j]) ++out.articulated;  // from the source or its mirror image
  }

  // The target's space.
  model::VisemeSpace& s = out.space;
  s.reference.set_schema_version(1);
  s.reference.set_session(name);
  s.reference.set_frame_index(0);
  s.reference.set_vertex_count(static_cast<uint32_t>(total));
  {
    std::string v(12 * total, '\0'), g(total, '\0'), f(12 * cut.faces.size(), '\0');
    for (size_t j = 0; j < total; ++j) {
      std::memcpy(&v[12 * j], cut.vertices_mm[j].data(), 12);
      g[j] = static_cast<char>(cut.grey.size() == total ? cut.grey[j] : 200);
    }
    for (size_t q = 0; q < cut.faces.size(); ++q)
      for (int c = 0; c < 3; ++c) {
        const uint32_t idx = static_cast<uint32_t>(cut.faces[q][c]);
        std::memcpy(&f[12 * q + 4 * static_cast<size_t>(c)], &idx, 4);
      }
    s.reference.set_vertices(v);
    s.reference.set_grey(g);
    s.reference.set_faces(f);
  }
  s.crop = source.crop;
  for (size_t j = 0; j < total; ++j) s.vertices.push_back(static_cast<uint32_t>(j));
  s.vertex_weights = weights;
  for (const Eigen::Vector3i& f : cut.faces)
    for (int c = 0; c < 3; ++c) s.faces.push_back(static_cast<uint32_t>(f[c]));
  s.weights_source = "transferred from the source space's (" + source.weights_source + ")";
  s.shape.mean = mean;
  s.shape.components = components;
  s.shape.variance = source.shape.variance;
  s.shape.samples = source.shape.samples;
  s.shape.weights.resize(3 * static_cast<Eigen::Index>(total));
  for (size_t j = 0; j < total; ++j) s.shape.weights.segment<3>(3 * static_cast<Eigen::Index>(j)).setConstant(weights[j]);
  s.shape.total_weighted_variance = source.shape.total_weighted_variance;
  s.shape.dual = model::DualBasis(components.cast<double>());
  s.plain_variance_share = source.plain_variance_share;
  s.clusters = source.clusters;
  s.cluster_visemes = source.cluster_visemes;
  s.frames = source.frames;
  s.sessions = source.sessions;
  s.provenance = source.provenance;
  s.provenance["transfer"] = "onto " + name;
  // The lips: the target vertices nearest the source's lip vertices once fitted, each on its side.
  if (source.lips.found()) {
    const auto nearest_on = [&](int source_vertex, bool upper) {
      for (const PointIndex::Hit& h : target_index.Nearest(out.fit.fitted[static_cast<size_t>(source_vertex)], 16))
        if (out.reach[h.index] > 0 && out.upper_lip[h.index] == upper) return static_cast<int>(h.index);
      return -1;
    };
    s.lips.upper = nearest_on(source.lips.upper, true);
    s.lips.lower = nearest_on(source.lips.lower, false);
    if (s.lips.found())
      s.lips.reference_distance_mm =
          (target_head.vertices_mm[static_cast<size_t>(s.lips.upper)] - target_head.vertices_mm[static_cast<size_t>(s.lips.lower)]).norm();
  }
  return out;
}

}  // namespace articula::transfer
