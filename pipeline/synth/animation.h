// An aligned utterance to a path through a viseme space at a frame rate,
// by one of the methods: the paper's (the baseline), the smoothed
// trajectory through the core means, or coarticulation by dominance
// learned from the space's frames (the default). What `articula animate`
// and the animation evaluation share.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "pipeline/core/status.h"
#include "pipeline/model/viseme_space.h"
#include "pipeline/speech/alignment.h"
#include "pipeline/synth/dominance.h"
#include "pipeline/synth/trajectory.h"

namespace articula::synth {

enum class Method { kPaper, kTrajectory, kDominance };
Expected<Method> MethodNamed(const std::string& name);  // "paper", "trajectory" or "dominance"
const char* MethodName(Method method);

// What the methods need besides the space: the trajectory's options and,
// for the dominance method, its model learned from the space (once per space).
struct MethodModels {
  TrajectoryOptions trajectory;
  std::optional<DominanceModel> dominance;
};
// The dominance model is learned only when `method` needs it.
Expected<MethodModels> PrepareMethod(const model::VisemeSpace& space, Method method,
                                     const TrajectoryOptions& trajectory = {}, const DominanceOptions& dominance = {});

// A /p b m/ counts as closed when the lip gap falls to this within the phone.
inline constexpr double kClosedGapMm = 1.0;
// The lip gap (model::LipGapMm) of every frame of a path; empty without lip vertices.
std::vector<double> PathLipGaps(const model::VisemeSpace& space, const Eigen::MatrixXf& path);
// The least of per-frame values over the frames at `fps` that overlap
// [start_s, end_s); infinite when none does.
double LeastWithin(const std::vector<double>& per_frame, double fps, double start_s, double end_s);

// k x frames; frame f covers [f / fps, (f + 1) / fps) of the alignment.
Expected<Eigen::MatrixXf> AnimatePath(const model::VisemeSpace& space, const speech::Alignment& alignment, Method method,
                                      double fps, const MethodModels& models);

}  // namespace articula::synth
