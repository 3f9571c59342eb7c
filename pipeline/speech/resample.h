// Audio for speech recognition: any rate and channel count down to the
// 16 kHz mono that PocketSphinx's en-us model was trained on. The
// channels are averaged, then the rate converted with libsoxr (its
// high-quality preset: passband to 91 % of the new Nyquist frequency, stop
// band attenuated by over 100 dB), so nothing above 8 kHz aliases into the
// speech band. Without dither, so the same input gives the same samples.
#pragma once

#include <cstdint>
#include <vector>

#include "pipeline/core/status.h"
#include "pipeline/io/wav_io.h"

namespace articula::speech {

constexpr int kRecognitionRateHz = 16000;

// Mono at `rate_hz`, 16-bit. Fails, naming what was expected, on audio
// with no samples, no channels, a sample count that is not a whole number
// of frames, or a rate outside 1 kHz-384 kHz.
Expected<std::vector<int16_t>> ToMono(const io::Audio& audio, int rate_hz = kRecognitionRateHz);

}  // namespace articula::speech
