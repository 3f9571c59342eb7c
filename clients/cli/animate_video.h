// `articula animate --video OUT.mp4`: the animated face shaded, the phone
// and time written under it, with the audio, encoded by Debian's ffmpeg
// (run as an external program: raw frames on its standard input).
#pragma once

#include <string>

#include <Eigen/Core>

#include "pipeline/core/status.h"
#include "pipeline/model/viseme_space.h"
#include "pipeline/speech/alignment.h"

namespace articula::cli {

// `wav`: the audio to mux in; `mp4` is written as given (the caller renames
// it into place). Fails with one line when ffmpeg is missing or fails.
Status WriteAnimationVideo(const model::VisemeSpace& space, const Eigen::MatrixXf& path, double fps,
                           const speech::Alignment& alignment, const std::string& wav, const std::string& mp4);

}  // namespace articula::cli
