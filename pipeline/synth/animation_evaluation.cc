#include "pipeline/synth/animation_evaluation.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <opencv2/calib3d.hpp>

#include "pipeline/io/npy.h"
#include "pipeline/io/pcd.h"
#include "pipeline/sim/default_rig.h"
#include "pipeline/speech/coarticulation.h"
#include "pipeline/speech/festival.h"
#include "pipeline/speech/resample.h"
#include "pipeline/synth/phone_slots.h"

namespace articula::synth {

namespace fs = std::filesystem;

namespace {

constexpr double kSlotS = 0.01;

std::string Stem(uint64_t frame) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%06llu", static_cast<unsigned long long>(frame));
  return buf;
}

double LipGap(const std::vector<cv::Vec3f>& v, const model::LipVertices& lips) {
  return cv::norm(v[static_cast<size_t>(lips.upper)] - v[static_cast<size_t>(lips.lower)]) - lips.reference_distance_mm;
}

// Frame by frame, a face against its truth: the lips' largest error, the
// mouth's mean error and both lip gaps; Finish makes the score.
class FrameScorer {
 public:
  FrameScorer(const model::VisemeSpace& space, const std::vector<cv::Vec2d>& material, const sim::HeadModel& head)
      : space_(space), material_(material), head_(head) {}

  void Add(const std::vector<cv::Vec3f>& synth, const std::vector<cv::Vec3f>& truth) {
    double worst = 0;
    for (size_t i = 0; i < synth.size(); ++i) {
      if (!std::isfinite(material_[i][0])) continue;
      const double e = cv::norm(synth[i] - truth[i]);
      if (OnLips(material_[i], head_)) worst = std::max(worst, e);
      if (InMouth(material_[i], head_)) {
        mouth_ += e;
        ++mouth_n_;
        mouth_errors_.push_back(static_cast<float>(e));
      }
    }
    lve_ += worst;
    synth_gap.push_back(LipGap(synth, space_.lips));
    true_gap.push_back(LipGap(truth, space_.lips));
  }

  AnimationScore Finish() const {
    AnimationScore s;
    s.frames = static_cast<int>(synth_gap.size());
    s.lve_mm = lve_ / static_cast<double>(std::max(1, s.frames));
    s.mouth_mm = mouth_ / static_cast<double>(std::max(1L, mouth_n_));
    if (!mouth_errors_.empty()) {
      std::vector<float> e = mouth_errors_;
      const auto at = [&](double q) {
        const size_t i = std::min(e.size() - 1, static_cast<size_t>(q * static_cast<double>(e.size())));
        std::nth_element(e.begin(), e.begin() + static_cast<std::ptrdiff_t>(i), e.end());
        return static_cast<double>(e[i]);
      };
      s.mouth_median_mm = at(0.5);
      s.mouth_p95_mm = at(0.95);
    }
    double ms = 0, mt = 0;
    for (size_t i = 0; i < synth_gap.size(); ++i) {
      ms += synth_gap[i];
      mt += true_gap[i];
    }
    const double n = static_cast<double>(std::max<size_t>(1, synth_gap.size()));
    ms /= n;
    mt /= n;
    double sxy = 0, sxx = 0, syy = 0, se = 0;
    for (size_t i = 0; i < synth_gap.size(); ++i) {
      const double x = synth_gap[i] - ms, y = true_gap[i] - mt;
      sxy += x * y;
      sxx += x * x;
      syy += y * y;
      se += (synth_gap[i] - true_gap[i]) * (synth_gap[i] - true_gap[i]);
    }
    s.aperture_rms_mm = std::sqrt(se / n);
    s.aperture_r = sxx > 0 && syy > 0 ? sxy / std::sqrt(sxx * syy) : 0;
    return s;
  }

  std::vector<double> synth_gap, true_gap;  // per frame

 private:
  const model::VisemeSpace& space_;
  const std::vector<cv::Vec2d>& material_;
  const sim::HeadModel& head_;
  std::vector<float> mouth_errors_;
  double lve_ = 0, mouth_ = 0;
  long mouth_n_ = 0;
};

}  // namespace

Expected<std::map<uint64_t, TruthInstant>> ReadTruthInstants(const std::string& dir) {
  const std::string csv = (fs::path(dir) / "frames.csv").string();
  std::ifstream in(csv);
  if (!in) return Status::Error(csv + ": cannot open (the ground truth's frame table)");
  std::map<uint64_t, TruthInstant> out;
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    std::vector<double> v;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) v.push_back(std::strtod(cell.c_str(), nullptr));
    if (v.size() < 15) return Status::Error(csv + ": a row of " + std::to_string(v.size()) + " columns, 15 expected");
    TruthInstant t;
    speech::Articulation& a = t.head.articulation;
    a.jaw_open_mm = v[2];
    a.lip_round = v[3];
    a.lip_spread = v[4];
    a.lip_closure = v[5];
    a.tongue_up = v[6];
    t.head.blink = v[8];
    t.cam_from_head_translation_mm = {v[9], v[10], v[11]};
    t.rotation_deg = {v[12], v[13], v[14]};
    out[static_cast<uint64_t>(v[0])] = t;
  }
  return out;
}

Expected<sim::ReferenceFrameTruth> ReadReferenceTruth(const std::string& dir, uint64_t frame) {
  const fs::path d(dir);
  sim::ReferenceFrameTruth t;
  auto surface = io::ReadNpy((d / (Stem(frame) + "_surface.npy")).string());
  if (!surface) return surface.status();
  t.surface_xy = *surface;
  auto pcd = io::ReadPcd((d / (Stem(frame) + ".pcd")).string());
  if (!pcd) return pcd.status();
  t.points_mm = pcd->points_mm;
  t.camera_matrix = sim::DefaultRigCalibration().camera_matrix;
  auto instants = ReadTruthInstants(dir);
  if (!instants) return instants.status();
  const auto it = instants->find(frame);
  if (it == instants->end())
    return Status::Error((d / "frames.csv").string() + ": no row for 3D frame " + std::to_string(frame));
  t.pose.head = it->second.head;
  t.pose.cam_from_head_translation_mm = it->second.cam_from_head_translation_mm;
  t.pose.rotation_deg = it->second.rotation_deg;
  cv::Rodrigues(t.pose.rotation_deg * (CV_PI / 180), t.pose.cam_from_head_rotation);
  return t;
}

Expected<sim::VertexTruth> SpaceVertexTruth(const model::VisemeSpace& space, const sim::HeadModel& head,
                                            const sim::ReferenceFrameTruth& reference) {
  const float* v = reinterpret_cast<const float*>(space.reference.vertices().data());
  const auto& grid = space.reference.grid();
  std::vector<cv::Vec3f> vertices, directions;
  for (uint32_t i : space.vertices) {
    vertices.emplace_back(v[3 * i], v[3 * i + 1], v[3 * i + 2]);
    const cv::Vec3f radial(v[3 * i] - static_cast<float>(grid.axis_x_mm()), 0,
                           v[3 * i + 2] - static_cast<float>(grid.axis_z_mm()));
    directions.push_back(radial * (1.0f / std::max(1e-6f, static_cast<float>(cv::norm(radial)))));
  }
  return sim::VertexTruth::Create(head, reference, vertices, directions);
}

Expected<AnimationScore> ScoreTrainingFrames(const model::VisemeSpace& space, const sim::VertexTruth& truth,
                                             const std::string& ground_truth_dir) {
  if (truth.material().size() != space.vertices.size())
    return Status::Error("training frames: the truth has " + std::to_string(truth.material().size()) +
                         " vertices, the space " + std::to_string(space.vertices.size()));
  auto instants = ReadTruthInstants(ground_truth_dir);
  if (!instants) return instants.status();
  const sim::HeadModel head;
  FrameScorer scorer(space, truth.material(), head);
  // The reference's session is the one this ground truth belongs to.
  uint32_t session = 0;
  for (size_t i = 0; i < space.sessions.size(); ++i)
    if (space.sessions[i] == space.reference.session()) session = static_cast<uint32_t>(i);
  std::vector<cv::Vec3f> true_face;
  for (const model::SpaceFrame& f : space.frames) {
    if (f.session != session) continue;
    const auto it = instants->find(f.frame_index);
    if (it == instants->end()) continue;
    truth.At(head, it->second.head, &true_face);
    scorer.Add(model::FacePointsAt(space, f.coordinates), true_face);
  }
  AnimationScore s = scorer.Finish();
  if (s.frames == 0)
    return Status::Error(ground_truth_dir + ": no training frame of the space has a row in frames.csv");
  return s;
}

bool OnLips(const cv::Vec2d& m, const sim::HeadModel& head) {
  return std::abs(m[0]) <= head.mouth_width() / 2 && std::abs(m[1] - head.mouth_y()) <= 8 * head.identity().lip_thickness;
}
bool InMouth(const cv::Vec2d& m, const sim::HeadModel& head) {
  const sim::Identity& id = head.identity();
  return std::abs(m[0]) <= 35 * id.face_width && m[1] >= head.mouth_y() - 15 * id.face_length &&
         m[1] <= head.mouth_y() + 20 * id.face_length;
}

AnimationScore Combine(const std::vector<AnimationScore>& scores) {
  AnimationScore out;
  double lve = 0, mouth = 0, sq = 0, r = 0, median = 0, p95 = 0;
  for (const AnimationScore& s : scores) {
    out.frames += s.frames;
    lve += s.lve_mm * s.frames;
    mouth += s.mouth_mm * s.frames;
    median += s.mouth_median_mm * s.frames;
    p95 += s.mouth_p95_mm * s.frames;
    sq += s.aperture_rms_mm * s.aperture_rms_mm * s.frames;
    r += s.aperture_r * s.frames;
    out.bilabials += s.bilabials;
    out.closed += s.closed;
    out.truth_closed += s.truth_closed;
    out.max_sd = std::max(out.max_sd, s.max_sd);
    out.finite = out.finite && s.finite;
  }
  if (out.frames > 0) {
    out.lve_mm = lve / out.frames;
    out.mouth_mm = mouth / out.frames;
    out.mouth_median_mm = median / out.frames;
    out.mouth_p95_mm = p95 / out.frames;
    out.aperture_rms_mm = std::sqrt(sq / out.frames);
    out.aperture_r = r / out.frames;  // the sentences' correlations, frame-weighted
  }
  return out;
}

SentenceScore CombineVoice(const std::vector<SentenceScore>& scores, const std::string& voice) {
  SentenceScore out;
  out.voice = voice;
  std::vector<AnimationScore> paper, trajectory, dominance, oracle;
  for (const SentenceScore& s : scores)
    if (s.voice == voice) {
      out.audio_s += s.audio_s;
      paper.push_back(s.paper);
      trajectory.push_back(s.trajectory);
      dominance.push_back(s.dominance);
      oracle.push_back(s.oracle);
    }
  out.paper = Combine(paper);
  out.trajectory = Combine(trajectory);
  out.dominance = Combine(dominance);
  out.oracle = Combine(oracle);
  return out;
}

Expected<std::vector<SentenceScore>> EvaluateAnimation(const model::VisemeSpace& space, const sim::VertexTruth& truth,
                                                       const std::vector<std::string>& sentences,
                                                       const EvaluationOptions& options,
                                                       const std::function<void(const SentenceScore&)>& progress) {
  if (truth.material().size() != space.vertices.size())
    return Status::Error("animation evaluation: the truth has " + std::to_string(truth.material().size()) +
                         " vertices, the space " + std::to_string(space.vertices.size()));
  if (!space.lips.found()) return Status::Error("animation evaluation: the space has no lip vertices");
  const auto& material = truth.material();
  const auto known = [&](size_t i) { return std::isfinite(material[i][0]); };
  if (!known(static_cast<size_t>(space.lips.upper)) || !known(static_cast<size_t>(space.lips.lower)))
    return Status::Error("animation evaluation: the space's lip vertices have no material point in the truth");
  auto aligner = speech::Aligner::Create(options.aligner);
  if (!aligner) return aligner.status();
  const sim::HeadModel head(options.identity);
  auto models = PrepareMethod(space, Method::kDominance, options.trajectory, options.dominance);
  if (!models) return models.status();
  std::vector<SentenceScore> out;
  std::vector<cv::Vec3f> slot_truth, frame_truth;
  for (const std::string& text : sentences)
    for (const std::string& voice : options.voices) {
      SentenceScore score;
      score.text = text;
      score.voice = voice;
      auto u = speech::Synthesize(text, voice);
      if (!u) return u.status();
      auto mono = speech::ToMono(u->audio);
      if (!mono) return mono.status();
      score.audio_s = static_cast<double>(mono->size()) / speech::kRecognitionRateHz;
      auto alignment = (*aligner)->Align(*mono, text);
      if (!alignment) return Status::Error("'" + text + "' (" + voice + "): " + alignment.message());
      const speech::Coarticulation speech_truth(u->phones, speech::CoarticulationOptions());
      // The truth per frame, averaged over the frame's slots as the paths are.
      const double duration = static_cast<double>(SlotsOf(*alignment).size()) * kSlotS;
      const Eigen::Index frames =
          std::max<Eigen::Index>(1, static_cast<Eigen::Index>(std::ceil(duration * options.fps - 1e-9)));
      std::vector<std::vector<cv::Vec3f>> truth_frames(static_cast<size_t>(frames));
      for (Eigen::Index f = 0; f < frames; ++f) {
        frame_truth.assign(space.vertices.size(), cv::Vec3f(0, 0, 0));
        int slots = 0;
        for (double t = (std::floor(static_cast<double>(f) / options.fps / kSlotS) + 0.5) * kSlotS;
             t < static_cast<double>(f + 1) / options.fps; t += kSlotS, ++slots) {
          sim::HeadPose pose;
          pose.articulation = speech_truth.At(t);
          truth.At(head, pose, &slot_truth);
          for (size_t i = 0; i < slot_truth.size(); ++i) frame_truth[i] += slot_truth[i];
        }
        for (cv::Vec3f& v : frame_truth) v *= 1.0f / static_cast<float>(std::max(1, slots));
        truth_frames[static_cast<size_t>(f)] = frame_truth;
      }
      // The best the space can do: each true frame projected into it.
      Eigen::MatrixXf oracle(space.components(), frames);
      for (Eigen::Index f = 0; f < frames; ++f) {
        Eigen::VectorXf x = space.shape.mean;
        for (size_t i = 0; i < space.vertices.size(); ++i)
          if (known(i))
            for (int c = 0; c < 3; ++c) x[static_cast<Eigen::Index>(3 * i) + c] = truth_frames[static_cast<size_t>(f)][i][c];
        oracle.col(f) = model::Project(space.shape, x);
      }
      const Method methods[3] = {Method::kPaper, Method::kTrajectory, Method::kDominance};
      AnimationScore* scores[4] = {&score.paper, &score.trajectory, &score.dominance, &score.oracle};
      for (int m = 0; m < 4; ++m) {
        Eigen::MatrixXf path;
        if (m == 3) {
          path = oracle;
        } else {
          auto p = AnimatePath(space, *alignment, methods[m], options.fps, *models);
          if (!p) return p.status();
          path = std::move(*p);
        }
        FrameScorer scorer(space, material, head);
        bool finite = true;
        double max_sd = 0;
        const Eigen::Index n_frames = std::min(frames, path.cols());
        for (Eigen::Index f = 0; f < n_frames; ++f) {
          const Eigen::VectorXf& a = path.col(f);
          for (Eigen::Index j = 0; j < a.size(); ++j) {
            finite = finite && std::isfinite(a[j]);
            max_sd = std::max(max_sd, std::abs(a[j]) / std::sqrt(space.shape.variance[j]));
          }
          scorer.Add(model::FacePointsAt(space, a), truth_frames[static_cast<size_t>(f)]);
        }
        AnimationScore s = scorer.Finish();
        s.finite = finite;
        s.max_sd = max_sd;
        // Bilabials on Festival's own timing (the truth's).
        for (const speech::Phone& p : u->phones) {
          if (p.name != "p" && p.name != "b" && p.name != "m") continue;
          ++s.bilabials;
          s.closed += LeastWithin(scorer.synth_gap, options.fps, p.start_s, p.end_s) <= kClosedGapMm ? 1 : 0;
          s.truth_closed += LeastWithin(scorer.true_gap, options.fps, p.start_s, p.end_s) <= kClosedGapMm ? 1 : 0;
        }
        *scores[m] = s;
      }
      if (progress) progress(score);
      out.push_back(std::move(score));
    }
  return out;
}

}  // namespace articula::synth
