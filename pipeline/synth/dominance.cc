#include "pipeline/synth/dominance.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Cholesky>

#include "pipeline/synth/paper_path.h"

namespace articula::synth {

bool DominanceOptions::IsValid(std::string* error) const {
  const auto positive = [](const std::vector<double>& v) {
    return !v.empty() && std::all_of(v.begin(), v.end(), [](double x) { return x > 0 && std::isfinite(x); });
  };
  if (!positive(rates) || !positive(closure_rates) || !positive(closure_strengths) || !(variance_floor > 0) ||
      !(ridge > 0) || !(unknown_strength > 0) || !(reach_s > 0) || !(max_gap_factor >= 1) || !(max_target_sd > 0)) {
    *error = "dominance: positive rates and strengths, variance_floor, ridge, unknown_strength, reach_s, "
             "max_target_sd > 0 and max_gap_factor >= 1 expected";
    return false;
  }
  return true;
}

namespace {

struct Segment {
  int cluster = -1;  // -1: a phone the space never saw
  double centre_s = 0;
};

// The weights D_i(t) / sum D of the segments near t; `first` is where the
// search starts (segments in time order, instants increasing).
struct Blend {
  Blend(const std::vector<Segment>* s, const DominanceModel* m) : segments(s), model(m) {}
  const std::vector<Segment>* segments;
  const DominanceModel* model;
  size_t first = 0;
  std::vector<std::pair<size_t, double>> weights;

  void At(double t) {
    const auto& s = *segments;
    while (first < s.size() && s[first].centre_s < t - model->reach_s) ++first;
    weights.clear();
    double sum = 0;
    for (size_t i = first; i < s.size() && s[i].centre_s <= t + model->reach_s; ++i) {
      const int c = s[i].cluster;
      const bool closure = c >= 0 && model->closure[static_cast<size_t>(c)];
      const double alpha = c >= 0 ? model->strength[static_cast<size_t>(c)] : model->unknown_strength;
      const double d = alpha * std::exp(-(closure ? model->closure_rate : model->rate) * std::abs(t - s[i].centre_s));
      weights.emplace_back(i, d);
      sum += d;
    }
    if (weights.empty() && !s.empty()) {  // beyond every phone's reach: the nearest
      size_t best = 0;
      for (size_t i = 1; i < s.size(); ++i)
        if (std::abs(s[i].centre_s - t) < std::abs(s[best].centre_s - t)) best = i;
      weights.emplace_back(best, 1.0);
      sum = 1;
    }
    for (auto& [i, w] : weights) w /= sum;
  }
};

// The target of a segment that is not learned: a closure's core, an unknown phone's SIL core or the mean.
Eigen::VectorXd FixedTarget(const DominanceModel& m, int cluster) {
  return cluster >= 0 ? Eigen::VectorXd(m.targets.col(cluster)) : Eigen::VectorXd::Zero(m.targets.rows());
}

}  // namespace

Expected<DominanceModel> LearnDominance(const model::VisemeSpace& space, const DominanceOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) return Status::Error(error);
  const Eigen::Index k = space.components();
  const size_t clusters = space.clusters.size();
  if (clusters == 0) return Status::Error("dominance: the viseme space has no phone clusters");
  DominanceModel m;
  m.reach_s = options.reach_s;
  m.unknown_strength = options.unknown_strength;
  m.targets = Eigen::MatrixXd::Zero(k, static_cast<Eigen::Index>(clusters));
  const double total = space.shape.variance.sum();
  for (size_t c = 0; c < clusters; ++c) {
    const model::PhoneCluster& cl = space.clusters[c];
    if (cl.core_mean.size() == k) m.targets.col(static_cast<Eigen::Index>(c)) = cl.core_mean;
    const bool closure = std::find(options.closures.begin(), options.closures.end(), cl.phone) != options.closures.end();
    m.closure.push_back(closure);
    const double spread = cl.covariance.rows() == k ? cl.covariance.diagonal().sum() : total;
    m.strength.push_back(closure ? 1.0 / options.variance_floor : total / (spread + options.variance_floor * total));
  }
  const Eigen::MatrixXd core = m.targets;
  const std::vector<double> plain_strength = m.strength;

  // The training frames in time order per session, in runs of consecutive frames.
  std::vector<size_t> order;
  for (size_t i = 0; i < space.frames.size(); ++i)
    if (space.frames[i].coordinates.size() == k) order.push_back(i);
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    const model::SpaceFrame &x = space.frames[a], &y = space.frames[b];
    return x.session != y.session ? x.session < y.session : x.time_ns < y.time_ns;
  });
  const auto time_of = [&](size_t i) { return 1e-9 * static_cast<double>(space.frames[order[i]].time_ns); };
  std::vector<double> steps;
  for (size_t i = 1; i < order.size(); ++i)
    if (space.frames[order[i]].session == space.frames[order[i - 1]].session) steps.push_back(time_of(i) - time_of(i - 1));
  if (steps.size() < 10) return Status::Error("dominance: the space holds too few timed training frames to learn from");
  std::nth_element(steps.begin(), steps.begin() + static_cast<std::ptrdiff_t>(steps.size() / 2), steps.end());
  const double period = steps[steps.size() / 2];
  if (!(period > 0)) return Status::Error("dominance: the training frames have no times");
  std::vector<std::vector<Segment>> run_segments;
  std::vector<std::vector<size_t>> run_frames;
  const ClusterIndex index(space);
  for (size_t a = 0; a < order.size();) {
    size_t b = a + 1;
    while (b < order.size() && space.frames[order[b]].session == space.frames[order[a]].session &&
           time_of(b) - time_of(b - 1) <= options.max_gap_factor * period)
      ++b;
    std::vector<Segment> segs;
    for (size_t i = a; i < b;) {
      size_t j = i;
      while (j < b && space.frames[order[j]].occurrence == space.frames[order[i]].occurrence &&
             space.frames[order[j]].phone == space.frames[order[i]].phone)
        ++j;
      Segment s;
      s.cluster = index.Of(space.frames[order[i]].phone);
      s.centre_s = 0.5 * (time_of(i) + time_of(j - 1));
      segs.push_back(s);
      i = j;
    }
    run_segments.push_back(std::move(segs));
    run_frames.emplace_back(order.begin() + static_cast<std::ptrdiff_t>(a), order.begin() + static_cast<std::ptrdiff_t>(b));
    a = b;
  }
  m.runs = static_cast<int>(run_frames.size());
  m.frames = static_cast<int>(order.size());

  // The learned clusters: those spoken here that are not closures.
  std::vector<Eigen::Index> column(clusters, -1);
  std::vector<size_t> learned;
  for (const auto& segs : run_segments)
    for (const Segment& s : segs)
      if (s.cluster >= 0 && !m.closure[static_cast<size_t>(s.cluster)] && column[static_cast<size_t>(s.cluster)] < 0) {
        column[static_cast<size_t>(s.cluster)] = static_cast<Eigen::Index>(learned.size());
        learned.push_back(static_cast<size_t>(s.cluster));
      }
  const Eigen::Index p = static_cast<Eigen::Index>(learned.size());
  const Eigen::Index rows = static_cast<Eigen::Index>(order.size());
  Eigen::MatrixXd y(rows, k);
  {
    Eigen::Index r = 0;
    for (const auto& frames : run_frames)
      for (size_t f : frames) y.row(r++) = space.frames[f].coordinates.cast<double>().transpose();
  }
  Eigen::MatrixXd prior(p, k);
  for (Eigen::Index c = 0; c < p; ++c) prior.row(c) = core.col(static_cast<Eigen::Index>(learned[static_cast<size_t>(c)])).transpose();

  double best = std::numeric_limits<double>::infinity();
  DominanceModel trial = m;
  Eigen::MatrixXd g(rows, p), offset(rows, k);
  for (double rate : options.rates)
    for (double closure_rate : options.closure_rates)
      for (double closure_strength : options.closure_strengths) {
        trial.rate = rate;
        trial.closure_rate = closure_rate;
        trial.closure_strength = closure_strength;
        for (size_t c = 0; c < clusters; ++c)
          trial.strength[c] = m.closure[c] ? closure_strength * plain_strength[c] : plain_strength[c];
        g.setZero();
        offset.setZero();
        Eigen::Index r = 0;
        for (size_t run = 0; run < run_frames.size(); ++run) {
          Blend blend(&run_segments[run], &trial);
          for (size_t f : run_frames[run]) {
            blend.At(1e-9 * static_cast<double>(space.frames[f].time_ns));
            for (const auto& [i, w] : blend.weights) {
              const int c = run_segments[run][i].cluster;
              if (c >= 0 && column[static_cast<size_t>(c)] >= 0)
                g(r, column[static_cast<size_t>(c)]) += w;
              else
                offset.row(r) += w * FixedTarget(trial, c).transpose();
            }
            ++r;
          }
        }
        Eigen::MatrixXd normal = g.transpose() * g;
        normal.diagonal().array() += options.ridge;
        Eigen::MatrixXd targets = normal.ldlt().solve(g.transpose() * (y - offset) + options.ridge * prior);
        // Within the space's +-max_target_sd: a blend of targets then is too.
        for (Eigen::Index j = 0; j < k; ++j) {
          const double limit = options.max_target_sd * std::sqrt(std::max(space.shape.variance[j], 0.0));
          targets.col(j) = targets.col(j).cwiseMax(-limit).cwiseMin(limit);
        }
        const double residual = (g * targets + offset - y).squaredNorm();
        if (residual < best) {
          best = residual;
          m.rate = rate;
          m.closure_rate = closure_rate;
          m.closure_strength = closure_strength;
          m.strength = trial.strength;
          for (Eigen::Index c = 0; c < p; ++c)
            m.targets.col(static_cast<Eigen::Index>(learned[static_cast<size_t>(c)])) = targets.row(c).transpose();
          m.rms = std::sqrt(residual / static_cast<double>(rows));
          m.core_rms = std::sqrt((g * prior + offset - y).squaredNorm() / static_cast<double>(rows));
        }
      }
  return m;
}

Eigen::MatrixXf DominancePath(const model::VisemeSpace& space, const DominanceModel& model,
                              const std::vector<PhoneSlot>& slots, double fps, double slot_s) {
  const ClusterIndex index(space);
  std::vector<Segment> segments;
  for (size_t i = 0; i < slots.size();) {
    size_t j = i;
    while (j < slots.size() && slots[j].phone_index == slots[i].phone_index) ++j;
    Segment s;
    s.cluster = index.Of(slots[i].phone);
    if (s.cluster >= 0 && space.clusters[static_cast<size_t>(s.cluster)].phone != slots[i].phone &&
        slots[i].phone != "SIL")
      s.cluster = -1;  // never seen: weak, towards the SIL cluster below
    s.centre_s = 0.5 * static_cast<double>(i + j) * slot_s;
    segments.push_back(s);
    i = j;
  }
  const int sil = index.Of("SIL");
  Eigen::MatrixXf a = Eigen::MatrixXf::Zero(model.targets.rows(), static_cast<Eigen::Index>(slots.size()));
  Blend blend(&segments, &model);
  for (size_t i = 0; i < slots.size(); ++i) {
    blend.At((static_cast<double>(i) + 0.5) * slot_s);
    Eigen::VectorXd v = Eigen::VectorXd::Zero(model.targets.rows());
    for (const auto& [s, w] : blend.weights) {
      const int c = segments[s].cluster >= 0 ? segments[s].cluster : sil;
      if (c >= 0) v += w * model.targets.col(c);
    }
    a.col(static_cast<Eigen::Index>(i)) = v.cast<float>();
  }
  return SlotsToFrames(a, slot_s, fps);
}

}  // namespace articula::synth
