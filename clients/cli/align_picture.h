// A picture of an alignment, to check it by eye without Praat: the
// waveform, a spectrogram (0-8 kHz, dark is loud, as Praat draws it) and
// below them the word, phone and viseme tiers, with each phone boundary
// drawn down through the spectrogram. Unmatched words are red. A reference
// timeline (the evaluation's Festival phones) gets a tier of its own.
// At most `max_seconds` from the start are drawn (3 px per 10 ms frame).
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "pipeline/core/status.h"
#include "pipeline/speech/alignment.h"
#include "pipeline/speech/phone_timeline.h"
#include "pipeline/speech/viseme_table.h"

namespace articula::cli {

struct AlignmentPictureOptions {
  double max_seconds = 20;
  const speech::VisemeTable* visemes = nullptr;
  const std::vector<speech::Phone>* reference = nullptr;
};

// `audio` is 16 kHz mono, the audio the alignment was made on.
cv::Mat3b RenderAlignmentPicture(std::span<const int16_t> audio, const speech::Alignment& alignment,
                                 const AlignmentPictureOptions& options);

// Renders and writes a PNG atomically.
Status WriteAlignmentPicture(const std::string& path, std::span<const int16_t> audio,
                             const speech::Alignment& alignment, const AlignmentPictureOptions& options);

}  // namespace articula::cli
