// What the virtual rig's face says: sentences spoken by Festival one after
// another with a pause between them, as one audio track, one phone timeline
// and one transcript entry per sentence, cut to a duration.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "pipeline/core/status.h"
#include "pipeline/io/session.h"
#include "pipeline/io/wav_io.h"
#include "pipeline/speech/phone_timeline.h"

namespace articula::cli {

struct SpeechScript {
  io::Audio audio;                          // 16-bit mono
  std::vector<speech::Phone> phones;        // session time; "pau" between sentences
  std::vector<io::TranscriptEntry> transcript;
  double duration_s = 0;
};

// Reads one sentence per non-empty line ('#' starts a comment line).
Expected<std::vector<std::string>> ReadSentences(const std::string& path);

// Speaks `sentences` in order, pause_s apart, until `seconds` are filled
// (seconds <= 0: all of them); the script then lasts exactly `seconds`, the
// last sentence cut off if need be. `progress` is told each sentence.
Expected<SpeechScript> BuildSpeechScript(const std::vector<std::string>& sentences, double seconds, double pause_s,
                                         const std::function<void(int, const std::string&)>& progress);

}  // namespace articula::cli
