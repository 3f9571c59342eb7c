#include "pipeline/io/wav_io.h"

#include <sndfile.h>

namespace articula::io {

Expected<Audio> ReadAudio(const std::string& path) {
  SF_INFO info{};
  SNDFILE* f = sf_open(path.c_str(), SFM_READ, &info);
  if (!f) return Status::Error(path + ": not a readable audio file (" + sf_strerror(nullptr) + ")");
  Audio a;
  a.sample_rate_hz = info.samplerate;
  a.channels = info.channels;
  a.samples.resize(static_cast<size_t>(info.frames) * info.channels);
  const sf_count_t got = sf_readf_short(f, a.samples.data(), info.frames);
  sf_close(f);
  if (got != info.frames) return Status::Error(path + ": audio data is truncated");
  return a;
}

}  // namespace articula::io
