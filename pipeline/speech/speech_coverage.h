// Does an alignment account for all the speech? A check on loudness that
// needs no acoustic model, so it does not share the decoder's blind spots:
// a text that leaves words out, or says other words, makes the decoder park
// the unexplained speech in a "silence". Each 10 ms frame's level (RMS over
// 25 ms, dB full scale) is compared with the recording's own range, from
// its noise floor (10th percentile) to its speech level (95th); a frame is
// loud above the middle of that range and within 20 dB of the speech level
// (a vowel is; a digitally silent pause makes the middle meaningless). A run of loud frames inside an
// aligned silence is speech the text does not have; a word none of whose
// frames is loud was not said.
#pragma once

#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "pipeline/speech/alignment.h"

namespace articula::speech {

struct CoverageOptions {
  // Recordings whose speech is less than this above their noise floor are
  // too noisy to judge by level (nothing is reported).
  double min_range_db = 15;
  // Loud runs shorter than this inside a silence are let be (a stop's
  // release or a breath at an aligned boundary): a syllable lasts longer.
  double min_run_s = 0.15;
  double loud_within_db = 20;
};

struct Coverage {
  bool judged = false;      // the recording's range allowed a judgement
  double floor_db = 0, speech_db = 0;
  std::vector<std::pair<double, double>> speech_in_silence;  // [start, end) s
  std::vector<int> silent_words;  // indices into Alignment::words
};

// RMS level of each 10 ms frame of 16 kHz audio, over 25 ms from its start.
std::vector<float> FrameLevelsDb(std::span<const int16_t> audio);

Coverage CheckCoverage(const Alignment& alignment, std::span<const int16_t> audio,
                       const CoverageOptions& options = CoverageOptions());

}  // namespace articula::speech
