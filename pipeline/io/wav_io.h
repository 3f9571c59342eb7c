// Audio files through libsndfile: 16-bit PCM in memory.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "pipeline/core/status.h"

namespace articula::io {

struct Audio {
  int sample_rate_hz = 0;
  int channels = 1;
  std::vector<int16_t> samples;  // interleaved
  double duration_s() const {
    return sample_rate_hz > 0 ? static_cast<double>(samples.size()) / channels / sample_rate_hz : 0.0;
  }
};

// Any format libsndfile reads (WAV, FLAC, ...), converted to 16-bit.
Expected<Audio> ReadAudio(const std::string& path);

// 16-bit PCM WAV, written atomically (whole or not at all).
Status WriteWav(const Audio& audio, const std::string& path);

}  // namespace articula::io
