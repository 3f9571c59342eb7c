// An aligned utterance to a path through a viseme space at a frame rate,
// by either method: the paper's (the baseline) or the trajectory (the
// default). What `articula animate` and the animation evaluation share.
#pragma once

#include <string>

#include <Eigen/Core>

#include "pipeline/core/status.h"
#include "pipeline/model/viseme_space.h"
#include "pipeline/speech/alignment.h"
#include "pipeline/synth/trajectory.h"

namespace articula::synth {

enum class Method { kPaper, kTrajectory };
Expected<Method> MethodNamed(const std::string& name);  // "paper" or "trajectory"
const char* MethodName(Method method);

// k x frames; frame f covers [f / fps, (f + 1) / fps) of the alignment.
Expected<Eigen::MatrixXf> AnimatePath(const model::VisemeSpace& space, const speech::Alignment& alignment, Method method,
                                      double fps, const TrajectoryOptions& options = {});

}  // namespace articula::synth
