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
// `voice` is a Festival voice: kal_diphone (festvox-kallpc16k, the
// default) or ked_diphone (festvox-kdlpc16k, another male US voice).
Expected<Utterance> Synthesize(const std::string& text, const std::string& voice = "kal_diphone");

}  // namespace articula::speech
