// Synthesis scored against the virtual rig's exact truth: sentences spoken
// by Festival (in the space's voice or another), aligned and animated by
// each method, and compared frame by frame with where the head model puts
// every reference vertex for Festival's own phone timing
// (sim::VertexTruth, through the vertices' material coordinates on the
// reference frame's truth). The true head is held still and does not
// blink, so the scores are the mouth's.
#pragma once

#include <functional>
#include <map>
#include <string>
#include <vector>

#include "pipeline/core/status.h"
#include "pipeline/model/viseme_space.h"
#include "pipeline/sim/vertex_truth.h"
#include "pipeline/speech/aligner.h"
#include "pipeline/synth/animation.h"

namespace articula::synth {

// One instant of the ground truth's frame table (frames.csv): the head's
// articulation and blink, and where the head was.
struct TruthInstant {
  sim::HeadPose head;
  cv::Vec3d cam_from_head_translation_mm, rotation_deg;
};
Expected<std::map<uint64_t, TruthInstant>> ReadTruthInstants(const std::string& ground_truth_dir);

// The truth of the space's reference frame from `articula simulate
// --ground-truth DIR` (NNNNNN_surface.npy, NNNNNN.pcd and frames.csv's row),
// on the virtual rig's default camera. Errors name the file.
Expected<sim::ReferenceFrameTruth> ReadReferenceTruth(const std::string& ground_truth_dir, uint64_t frame);

// The truth of the space's shape vertices: each one's material point sought
// along its cell's radial ray from the reference grid's axis, as
// registration places it.
Expected<sim::VertexTruth> SpaceVertexTruth(const model::VisemeSpace& space, const sim::HeadModel& head,
                                            const sim::ReferenceFrameTruth& reference);

struct AnimationScore {
  int frames = 0;
  double lve_mm = 0;          // per frame the largest lip-vertex error, averaged over frames
  double mouth_mm = 0;        // mean vertex error over the mouth region
  double mouth_median_mm = 0, mouth_p95_mm = 0;  // the same errors' median and 95th percentile
  double aperture_rms_mm = 0;  // of the lip gap (the space's lip vertices), against the truth's
  double aperture_r = 0;       // Pearson correlation of the two
  int bilabials = 0, closed = 0;  // /p b m/ spoken, and those whose synthesized lip gap falls to <= 1 mm
  int truth_closed = 0;          // the same on the truth (all, if the measure is sound)
  double max_sd = 0;             // the largest |coordinate| in standard deviations
  bool finite = true;
};

struct SentenceScore {
  std::string text, voice;
  double audio_s = 0;
  AnimationScore paper, trajectory, dominance;
  AnimationScore oracle;  // each true frame projected into the space: the floor any path has
};

struct EvaluationOptions {
  double fps = 25;
  std::vector<std::string> voices = {"kal_diphone", "ked_diphone"};
  TrajectoryOptions trajectory;
  DominanceOptions dominance;
  sim::Identity identity;  // whose head the truth is (the rig's own person by default)
  speech::AlignerOptions aligner;
};

// The space's own training frames (their coordinates, in the space)
// against the truth of their instants, from the training session's ground
// truth (frames.csv): how far from the truth the data every learned path
// is made of already is. Frames of other sessions are skipped.
Expected<AnimationScore> ScoreTrainingFrames(const model::VisemeSpace& space, const sim::VertexTruth& truth,
                                             const std::string& ground_truth_dir);

// Regions, on the neutral face's material coordinates (mm), for the rig's
// own person: the lips (|x| <= 25, |y - 50| <= 8) and the mouth (|x| <= 35,
// 35 <= y <= 70); another identity's scale with its face, mouth and lips.
bool OnLips(const cv::Vec2d& material, const sim::HeadModel& head);
bool InMouth(const cv::Vec2d& material, const sim::HeadModel& head);

// Sums several sentences' scores (frame-weighted means, counts added; the
// percentiles frame-weighted too, an approximation).
AnimationScore Combine(const std::vector<AnimationScore>& scores);
// Every method's scores combined over the sentences in one voice (text empty).
SentenceScore CombineVoice(const std::vector<SentenceScore>& scores, const std::string& voice);

// Per sentence and voice, in order. `progress` is told each one.
Expected<std::vector<SentenceScore>> EvaluateAnimation(const model::VisemeSpace& space, const sim::VertexTruth& truth,
                                                       const std::vector<std::string>& sentences,
                                                       const EvaluationOptions& options,
                                                       const std::function<void(const SentenceScore&)>& progress = nullptr);

}  // namespace articula::synth
