#include "pipeline/synth/animation.h"

#include "pipeline/synth/paper_path.h"

namespace articula::synth {

Expected<Method> MethodNamed(const std::string& name) {
  if (name == "paper") return Method::kPaper;
  if (name == "trajectory") return Method::kTrajectory;
  return Status::Error("--method " + name + ": expected paper or trajectory");
}

const char* MethodName(Method method) { return method == Method::kPaper ? "paper" : "trajectory"; }

Expected<Eigen::MatrixXf> AnimatePath(const model::VisemeSpace& space, const speech::Alignment& alignment, Method method,
                                      double fps, const TrajectoryOptions& options) {
  if (!(fps > 0 && fps <= 100)) return Status::Error("--fps: expected a rate in (0, 100] frames per second");
  if (space.clusters.empty()) return Status::Error("the viseme space has no phone clusters");
  const std::vector<PhoneSlot> slots = SlotsOf(alignment);
  if (slots.empty()) return Status::Error("the alignment has no phones");
  if (method == Method::kPaper) return PaperPath(space, slots, fps);
  return TrajectoryPath(space, slots, fps, options);
}

}  // namespace articula::synth
