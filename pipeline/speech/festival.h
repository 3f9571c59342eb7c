// Text to speech with Festival (Debian festival + festvox-kallpc16k): the
// audio and the exact phone timings the virtual rig's face follows.
#pragma once

#include <string>
#include <vector>

#include "pipeline/core/status.h"
#include "pipeline/io/wav_io.h"
#include "pipeline/speech/phone_timeline.h"

namespace articula::speech {

struct Utterance {
  std::string text;
  io::Audio audio;
  std::vector<Phone> phones;
};

// Runs `festival --batch` in a scratch directory (removed afterwards).
Expected<Utterance> Synthesize(const std::string& text);

}  // namespace articula::speech
