#include "pipeline/register/marker_match.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <tuple>

#include <Eigen/Geometry>

namespace articula::reg {
namespace {

using Points = Eigen::Matrix3Xd;

struct Hypothesis {
  int score = 0;
  double sse = 0;  // over the markers it explains, mm^2: breaks ties
  RigidPose frame_from_reference;
};

Points ToMatrix(const std::vector<Eigen::Vector3d>& v) {
  Points m(3, static_cast<Eigen::Index>(v.size()));
  for (size_t i = 0; i < v.size(); ++i) m.col(static_cast<Eigen::Index>(i)) = v[i];
  return m;
}

RigidPose Umeyama(const Points& src, const Points& dst) {
  const Eigen::Matrix4d m = Eigen::umeyama(src, dst, /*with_scaling=*/false);
  RigidPose p;
  p.rotation = m.topLeftCorner<3, 3>();
  p.translation = m.topRightCorner<3, 1>();
  return p;
}

// Per reference marker, the nearest frame marker under `pose` and its
// squared distance.
void Nearest(const Points& ref, const Points& frame, const RigidPose& pose, std::vector<int>* index,
             std::vector<double>* d2) {
  const Eigen::Index n = ref.cols();
  index->resize(static_cast<size_t>(n));
  d2->resize(static_cast<size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Vector3d p = pose.rotation * ref.col(i) + pose.translation;
    Eigen::Index k = 0;
    (*d2)[static_cast<size_t>(i)] = (frame.colwise() - p).colwise().squaredNorm().minCoeff(&k);
    (*index)[static_cast<size_t>(i)] = static_cast<int>(k);
  }
}

// Reference markers that land within sqrt(tol2) of a frame marker; -1 as
// soon as the count cannot reach `needed` (the pose cannot matter).
int Score(const Points& ref, const Points& frame, const RigidPose& pose, double tol2, int needed, double* sse) {
  const Eigen::Index n = ref.cols();
  int score = 0;
  *sse = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    if (score + (n - i) < needed) return -1;
    const Eigen::Vector3d p = pose.rotation * ref.col(i) + pose.translation;
    const double d2 = (frame.colwise() - p).colwise().squaredNorm().minCoeff();
    if (d2 <= tol2) {
      ++score;
      *sse += d2;
    }
  }
  return score;
}

// Mutually nearest pairs within sqrt(tol2): per reference marker, its frame
// marker or -1.
std::vector<int> MutualNearest(const Points& ref, const Points& frame, const RigidPose& pose, double tol2) {
  const Points posed = (pose.rotation * ref).colwise() + pose.translation;
  std::vector<int> out(static_cast<size_t>(ref.cols()), -1);
  for (Eigen::Index i = 0; i < ref.cols(); ++i) {
    Eigen::Index k = 0, back = 0;
    const double d2 = (frame.colwise() - posed.col(i)).colwise().squaredNorm().minCoeff(&k);
    if (d2 > tol2) continue;
    (posed.colwise() - frame.col(k)).colwise().squaredNorm().minCoeff(&back);
    if (back == i) out[static_cast<size_t>(i)] = static_cast<int>(k);
  }
  return out;
}

Eigen::MatrixXd Distances(const Points& p) {
  const Eigen::Index n = p.cols();
  Eigen::MatrixXd d(n, n);
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < n; ++j) d(i, j) = (p.col(i) - p.col(j)).norm();
  return d;
}

std::string Mm(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%g", v);
  return buf;
}

}  // namespace

bool MarkerMatchOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& field, const std::string& expected, double got) {
    *error = "marker match: " + field + " must be " + expected + ", got " + Mm(got);
    return false;
  };
  if (!(tolerance_mm > 0)) return fail("tolerance_mm", "positive", tolerance_mm);
  if (min_matched < 4)
    return fail("min_matched", "at least 4 (three markers always fit a pose; a fourth checks it)", min_matched);
  if (iterations < 1) return fail("iterations", "at least 1", iterations);
  if (!(min_triplet_side_mm > 0)) return fail("min_triplet_side_mm", "positive", min_triplet_side_mm);
  if (!(ambiguity_ratio > 0 && ambiguity_ratio < 1))
    return fail("ambiguity_ratio", "between 0 and 1 (exclusive)", ambiguity_ratio);
  if (!(nonrigid_radius_mm == 0 || nonrigid_radius_mm >= tolerance_mm))
    return fail("nonrigid_radius_mm", "0 (off) or at least tolerance_mm", nonrigid_radius_mm);
  if (!(distinct_ratio >= 1)) return fail("distinct_ratio", "at least 1", distinct_ratio);
  if (!(coherence_mm >= 0)) return fail("coherence_mm", "non-negative", coherence_mm);
  if (!(coherence_tolerance_mm > 0)) return fail("coherence_tolerance_mm", "positive", coherence_tolerance_mm);
  return true;
}

Expected<MarkerMatch> MatchMarkers(const std::vector<Eigen::Vector3d>& reference,
                                   const std::vector<Eigen::Vector3d>& frame, const MarkerMatchOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) return Status::Error(error);
  const int n = static_cast<int>(reference.size()), m = static_cast<int>(frame.size());
  const std::string counts = std::to_string(n) + " reference and " + std::to_string(m) + " frame markers";
  for (const auto* side : {&reference, &frame})
    for (size_t i = 0; i < side->size(); ++i)
      if (!(*side)[i].allFinite())
        return Status::Error("marker match: " + std::string(side == &reference ? "reference" : "frame") +
                             " marker " + std::to_string(i) + " is not finite");
  if (n < options.min_matched || m < options.min_matched)
    return Status::Error("marker match: " + counts + "; at least min_matched = " +
                         std::to_string(options.min_matched) + " are needed on each side");

  const Points ref = ToMatrix(reference), frm = ToMatrix(frame);
  const Eigen::MatrixXd dr = Distances(ref), df = Distances(frm);
  std::vector<std::tuple<double, int, int>> pairs;  // the frame's pair distances, sorted
  pairs.reserve(static_cast<size_t>(m) * (m - 1) / 2);
  for (int i = 0; i < m; ++i)
    for (int j = i + 1; j < m; ++j) pairs.emplace_back(df(i, j), i, j);
  std::sort(pairs.begin(), pairs.end());

  const double tol = options.tolerance_mm, tol2 = tol * tol, min_side = options.min_triplet_side_mm;
  std::mt19937 rng(options.seed);
  std::uniform_int_distribution<int> pick(0, n - 1);
  std::vector<Hypothesis> hypotheses;
  int best = -1, tried = 0;
  std::vector<int> near;
  std::vector<double> near_d2;
  for (int it = 0; it < options.iterations; ++it) {
    int a = 0, b = 0, c = 0;
    bool found = false;
    for (int attempt = 0; attempt < 1000 && !found; ++attempt) {
      a = pick(rng), b = pick(rng), c = pick(rng);
      if (a == b || a == c || b == c) continue;
      const double ab = dr(a, b), ac = dr(a, c), bc = dr(b, c);
      if (std::min({ab, ac, bc}) < min_side) continue;
      const double area2 = (ref.col(b) - ref.col(a)).cross(ref.col(c) - ref.col(a)).norm();  // twice the area
      found = area2 / std::max({ab, ac, bc}) >= min_side;  // the smallest altitude
    }
    if (!found) {
      if (it == 0)
        return Status::Error("marker match: no triplet of the " + std::to_string(n) +
                             " reference markers has sides and altitudes of at least min_triplet_side_mm = " +
                             Mm(min_side) + " mm");
      break;
    }
    const double ab = dr(a, b), ac = dr(a, c), bc = dr(b, c);
    Points src(3, 3), dst(3, 3);
    src << ref.col(a), ref.col(b), ref.col(c);
    for (auto p = std::lower_bound(pairs.begin(), pairs.end(), std::make_tuple(ab - tol, -1, -1));
         p != pairs.end() && std::get<0>(*p) <= ab + tol; ++p) {
      for (int flip = 0; flip < 2; ++flip) {
        const int fa = flip ? std::get<2>(*p) : std::get<1>(*p), fb = flip ? std::get<1>(*p) : std::get<2>(*p);
        for (int fc = 0; fc < m; ++fc) {
          if (fc == fa || fc == fb || std::abs(df(fa, fc) - ac) > tol || std::abs(df(fb, fc) - bc) > tol) continue;
          dst << frm.col(fa), frm.col(fb), frm.col(fc);
          Hypothesis h;
          h.frame_from_reference = Umeyama(src, dst);
          // A pose that cannot reach ambiguity_ratio of the best so far is
          // neither the best nor a rival to it.
          // (Less a margin of two: the refined match may explain a little fewer.)
          const int needed = std::max(
              4, best < 0 ? 4 : static_cast<int>(std::floor(options.ambiguity_ratio * hypotheses[best].score)) - 2);
          ++tried;
          h.score = Score(ref, frm, h.frame_from_reference, tol2, needed, &h.sse);
          if (h.score < needed) continue;
          // Three markers leave the pose tilted by their noise; refitted on
          // all it explains, it reaches the far markers too.
          Nearest(ref, frm, h.frame_from_reference, &near, &near_d2);
          Points s(3, h.score), d(3, h.score);
          int k = 0;
          for (int i = 0; i < n; ++i)
            if (near_d2[static_cast<size_t>(i)] <= tol2) {
              s.col(k) = ref.col(i);
              d.col(k++) = frm.col(near[static_cast<size_t>(i)]);
            }
          Hypothesis refit;
          refit.frame_from_reference = Umeyama(s.leftCols(k), d.leftCols(k));
          refit.score = Score(ref, frm, refit.frame_from_reference, tol2, 0, &refit.sse);
          if (refit.score > h.score || (refit.score == h.score && refit.sse < h.sse)) h = refit;
          hypotheses.push_back(h);
          const int last = static_cast<int>(hypotheses.size()) - 1;
          if (best < 0 || h.score > hypotheses[best].score ||
              (h.score == hypotheses[best].score && h.sse < hypotheses[best].sse))
            best = last;
        }
      }
    }
  }
  const int best_score = best < 0 ? 3 : hypotheses[best].score;
  auto too_few = [&](int explained) {
    return Status::Error("marker match: the best rigid match found explains " + std::to_string(explained) + " of " +
                         counts + " within tolerance_mm = " + Mm(tol) + " mm; at least min_matched = " +
                         std::to_string(options.min_matched) +
                         " are needed (a different face, or too few markers in view)");
  };
  if (best_score < options.min_matched) return too_few(best_score);

  // Refined on mutually nearest pairs until the assignment settles.
  MarkerMatch r;
  r.hypotheses = tried;
  r.frame_from_reference = hypotheses[best].frame_from_reference;
  std::vector<int> assign = MutualNearest(ref, frm, r.frame_from_reference, tol2);
  RigidAlignOptions align;
  align.outlier_mm = tol;
  align.min_markers = 3;
  for (int round = 0; round < 10; ++round) {
    std::vector<Eigen::Vector3d> s, d;
    for (int i = 0; i < n; ++i)
      if (assign[static_cast<size_t>(i)] >= 0) {
        s.push_back(reference[static_cast<size_t>(i)]);
        d.push_back(frame[static_cast<size_t>(assign[static_cast<size_t>(i)])]);
      }
    auto fit = AlignRigid(s, d, nullptr, align);
    if (!fit) return too_few(static_cast<int>(s.size()));
    r.frame_from_reference = fit->frame_from_reference;
    std::vector<int> next = MutualNearest(ref, frm, r.frame_from_reference, tol2);
    const bool settled = next == assign;
    assign = std::move(next);
    if (settled) break;
  }
  r.frame_of_reference = assign;
  r.rigid.assign(static_cast<size_t>(n), false);
  double sum2 = 0;
  for (int i = 0; i < n; ++i) {
    const int k = assign[static_cast<size_t>(i)];
    if (k < 0) continue;
    r.rigid[static_cast<size_t>(i)] = true;
    ++r.rigid_matched;
    sum2 += (r.frame_from_reference.rotation * ref.col(i) + r.frame_from_reference.translation - frm.col(k)).squaredNorm();
  }
  if (r.rigid_matched < options.min_matched) return too_few(r.rigid_matched);
  r.rms_mm = std::sqrt(sum2 / r.rigid_matched);

  // The best pose that assigns different markers: hypotheses by score, the
  // first sharing fewer than half of its pairs with the match.
  std::vector<int> order(hypotheses.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  std::stable_sort(order.begin(), order.end(), [&](int x, int y) {
    const auto& hx = hypotheses[static_cast<size_t>(x)];
    const auto& hy = hypotheses[static_cast<size_t>(y)];
    return hx.score != hy.score ? hx.score > hy.score : hx.sse < hy.sse;
  });
  for (int h : order) {
    const auto& hyp = hypotheses[static_cast<size_t>(h)];
    Nearest(ref, frm, hyp.frame_from_reference, &near, &near_d2);
    int shared = 0;
    for (int i = 0; i < n; ++i)
      if (near_d2[static_cast<size_t>(i)] <= tol2 && near[static_cast<size_t>(i)] == assign[static_cast<size_t>(i)])
        ++shared;
    if (2 * shared < hyp.score) {
      r.second_best = hyp.score;
      break;
    }
  }
  if (r.second_best > options.ambiguity_ratio * r.rigid_matched)
    return Status::Error("marker match: ambiguous: two different poses explain " + std::to_string(r.rigid_matched) +
                         " and " + std::to_string(r.second_best) + " of " + counts +
                         " (the second may explain at most ambiguity_ratio = " + Mm(options.ambiguity_ratio) +
                         " of the best); the constellation is nearly symmetric under a rotation");

  // The loose pass for markers that moved with speech.
  r.reference_of_frame.assign(static_cast<size_t>(m), -1);
  for (int i = 0; i < n; ++i)
    if (assign[static_cast<size_t>(i)] >= 0) r.reference_of_frame[static_cast<size_t>(assign[static_cast<size_t>(i)])] = i;
  if (options.nonrigid_radius_mm > 0) {
    const Points posed = (r.frame_from_reference.rotation * ref).colwise() + r.frame_from_reference.translation;
    const double inf = std::numeric_limits<double>::infinity();
    struct Candidate {
      int i, k;
      Eigen::Vector3d moved;  // frame minus posed reference, mm
    };
    std::vector<Candidate> candidates;
    for (int i = 0; i < n; ++i) {
      if (assign[static_cast<size_t>(i)] >= 0) continue;
      // The nearest and second-nearest unexplained frame markers...
      int k = -1;
      double d1 = inf, d2 = inf;
      for (int j = 0; j < m; ++j) {
        if (r.reference_of_frame[static_cast<size_t>(j)] >= 0) continue;
        const double d = (frm.col(j) - posed.col(i)).norm();
        if (d < d1) {
          d2 = d1;
          d1 = d;
          k = j;
        } else if (d < d2) {
          d2 = d;
        }
      }
      if (k < 0 || d1 > options.nonrigid_radius_mm || d2 < options.distinct_ratio * d1) continue;
      // ...and, from that frame marker, the unexplained reference markers.
      int back = -1;
      double e1 = inf, e2 = inf;
      for (int j = 0; j < n; ++j) {
        if (assign[static_cast<size_t>(j)] >= 0) continue;
        const double d = (frm.col(k) - posed.col(j)).norm();
        if (d < e1) {
          e2 = e1;
          e1 = d;
          back = j;
        } else if (d < e2) {
          e2 = d;
        }
      }
      if (back != i || e2 < options.distinct_ratio * e1) continue;
      candidates.push_back({i, k, frm.col(k) - posed.col(i)});
    }
    for (const auto& c : candidates) {
      // The nearest reference marker that is matched or a candidate, and
      // how it moved: a rigid neighbour did not.
      int nearest = -1;
      Eigen::Vector3d neighbour_moved = Eigen::Vector3d::Zero();
      for (int j = 0; j < n; ++j) {
        if (j == c.i || (nearest >= 0 && dr(c.i, j) >= dr(c.i, nearest))) continue;
        if (assign[static_cast<size_t>(j)] >= 0) {
          nearest = j;
          neighbour_moved = frm.col(assign[static_cast<size_t>(j)]) - posed.col(j);
        }
        for (const auto& o : candidates)
          if (o.i == j) {
            nearest = j;
            neighbour_moved = o.moved;
          }
      }
      if (nearest < 0 || dr(c.i, nearest) > options.coherence_mm ||
          (c.moved - neighbour_moved).norm() > options.coherence_tolerance_mm)
        continue;
      r.frame_of_reference[static_cast<size_t>(c.i)] = c.k;
      r.reference_of_frame[static_cast<size_t>(c.k)] = c.i;
    }
  }
  r.matched = 0;
  for (int k : r.frame_of_reference) r.matched += k >= 0;
  return r;
}

}  // namespace articula::reg
