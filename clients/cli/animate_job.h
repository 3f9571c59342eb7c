// `articula animate`: a recording of speech and its text become a face
// animation in a viseme space. The audio is aligned with its text (10 ms
// slots), the phones become a path through the space (pipeline/synth/:
// coarticulation by dominance by default, the paper's filter as the
// baseline), and the
// faces are written at the frame rate asked for.
#pragma once

#include <string>
#include <vector>

#include "pipeline/core/status.h"
#include "pipeline/speech/aligner.h"
#include "pipeline/synth/dominance.h"
#include "pipeline/synth/trajectory.h"

namespace articula::cli {

struct AnimateJob {
  std::string space;                 // SPACE.mcap
  std::string audio;                 // any file libsndfile reads; resampled to 16 kHz for the aligner
  std::string text;
  std::string text_source = "--text";
  std::vector<std::string> outputs;  // OUT.glb (with OUT.wav beside it) and/or DIR/ (a PLY per frame)
  std::string picture;               // optional .png: a strip of frames with their phones
  std::string video;                 // optional .mp4: the shaded face with the audio (ffmpeg)
  double fps = 25;
  std::string method = "dominance";  // or "trajectory", "paper"
  synth::TrajectoryOptions trajectory;
  synth::DominanceOptions dominance;
  speech::AlignerOptions aligner;
  bool quiet = false;
};

struct AnimateSummary {
  double audio_s = 0;
  int phones = 0, frames = 0;
  double align_s = 0, path_ms = 0, write_s = 0;
  int bilabials = 0, closed = 0;  // aligned /p b m/, and those whose synthesized lip gap falls to <= 1 mm
  std::vector<std::string> written;
};

// Checks the outputs first; every error names the input at fault and
// leaves no output behind.
Expected<AnimateSummary> RunAnimate(const AnimateJob& job);

}  // namespace articula::cli
