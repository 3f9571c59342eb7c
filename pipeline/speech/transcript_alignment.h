// A recording's audio aligned with its transcript: entries with the text
// said and roughly when (a rig session's /transcript channel). Each entry
// is aligned on its own stretch of audio, from halfway through the pause
// before it to halfway through the pause after it, so entries cannot steal
// each other's words and long sessions are aligned piece by piece. The last
// entry may be cut off by the end of the recording. One Alignment comes
// out, on the audio's clock.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "pipeline/core/status.h"
#include "pipeline/speech/aligner.h"

namespace articula::speech {

struct TimedText {
  std::string text;
  double start_s = 0, end_s = 0;  // on the audio's clock (0 = its first sample)
};

struct TranscriptAlignment {
  Alignment alignment;
  // One line per entry that could not be aligned ("entry 3 (12.40 s): ..."),
  // its words left unaligned and its stretch SIL; empty when all aligned.
  std::vector<std::string> problems;
  // What is expected of a recording and still worth saying: an entry cut
  // off by the end of the recording (its words said are aligned, the rest
  // unaligned), entries outside the recorded audio (unaligned).
  std::vector<std::string> warnings;
};

// `audio` is 16 kHz mono; entries are taken in time order, and where they
// overlap each keeps only audio no earlier entry took. Fails only on an
// entry that ends before it starts; an entry that does not align is a
// problem, not an error, so one bad entry does not lose the others.
Expected<TranscriptAlignment> AlignTranscript(Aligner& aligner, std::span<const int16_t> audio,
                                              const std::vector<TimedText>& entries);

}  // namespace articula::speech
