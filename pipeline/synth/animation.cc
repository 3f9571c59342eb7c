#include "pipeline/synth/animation.h"

#include <algorithm>
#include <limits>

#include "pipeline/synth/paper_path.h"

namespace articula::synth {

Expected<Method> MethodNamed(const std::string& name) {
  if (name == "paper") return Method::kPaper;
  if (name == "trajectory") return Method::kTrajectory;
  if (name == "dominance") return Method::kDominance;
  return Status::Error("--method " + name + ": expected paper, trajectory or dominance");
}

const char* MethodName(Method method) {
  return method == Method::kPaper ? "paper" : method == Method::kTrajectory ? "trajectory" : "dominance";
}

std::vector<double> PathLipGaps(const model::VisemeSpace& space, const Eigen::MatrixXf& path) {
  std::vector<double> gaps;
  if (!space.lips.found()) return gaps;
  for (Eigen::Index f = 0; f < path.cols(); ++f)
    gaps.push_back(model::LipGapMm(space.lips, model::Reconstruct(space.shape, path.col(f))));
  return gaps;
}

double LeastWithin(const std::vector<double>& per_frame, double fps, double start_s, double end_s) {
  double least = std::numeric_limits<double>::infinity();
  for (size_t f = 0; f < per_frame.size(); ++f)
    if (static_cast<double>(f + 1) / fps > start_s && static_cast<double>(f) / fps < end_s)
      least = std::min(least, per_frame[f]);
  return least;
}

Expected<MethodModels> PrepareMethod(const model::VisemeSpace& space, Method method,
                                     const TrajectoryOptions& trajectory, const DominanceOptions& dominance) {
  MethodModels m;
  std::string error;
  if (!trajectory.IsValid(&error)) return Status::Error(error);
  m.trajectory = trajectory;
  if (method == Method::kDominance) {
    auto d = LearnDominance(space, dominance);
    if (!d) return d.status();
    m.dominance = std::move(*d);
  }
  return m;
}

Expected<Eigen::MatrixXf> AnimatePath(const model::VisemeSpace& space, const speech::Alignment& alignment, Method method,
                                      double fps, const MethodModels& models) {
  if (!(fps > 0 && fps <= 100)) return Status::Error("--fps: expected a rate in (0, 100] frames per second");
  if (space.clusters.empty()) return Status::Error("the viseme space has no phone clusters");
  const std::vector<PhoneSlot> slots = SlotsOf(alignment);
  if (slots.empty()) return Status::Error("the alignment has no phones");
  if (method == Method::kPaper) return PaperPath(space, slots, fps);
  if (method == Method::kTrajectory) return TrajectoryPath(space, slots, fps, models.trajectory);
  if (!models.dominance) return Status::Error("the dominance method's model was not learned (PrepareMethod)");
  return DominancePath(space, *models.dominance, slots, fps);
}

}  // namespace articula::synth
