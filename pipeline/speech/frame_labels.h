// The phone spoken in each 3D frame of a recorded session: the trainer's
// labels. A 3D frame is labelled with the phone at the middle of its
// pattern group's exposures (its first and last camera frame).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "pipeline/speech/alignment.h"
#include "pipeline/speech/viseme_table.h"

namespace articula::speech {

struct FrameSpan {
  uint64_t index = 0;              // 3D frame index, as the other tools count them
  int64_t first_ns = 0, last_ns = 0;  // its first and last camera frame, session clock
};

struct FrameLabel {
  uint64_t index = 0;
  int64_t time_ns = 0;     // the middle of its exposures, session clock
  std::string phone;       // ARPAbet or SIL
  int viseme = -1;         // class in the table
  int word = -1;           // index into Alignment::words, -1 in silence
  int phone_index = -1;    // index into Alignment::phones, -1 outside the audio
};

// `origin_ns` is the session time of the alignment's t = 0 (its audio's
// first sample). Frames before the audio or after it are SIL.
std::vector<FrameLabel> LabelFrames(const Alignment& alignment, int64_t origin_ns,
                                    const std::vector<FrameSpan>& frames, const VisemeTable& visemes);

}  // namespace articula::speech
