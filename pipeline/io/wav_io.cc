#include "pipeline/io/wav_io.h"

#include <sndfile.h>

#include "pipeline/io/atomic_file.h"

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

Status WriteWav(const Audio& audio, const std::string& path) {
  if (audio.sample_rate_hz <= 0 || audio.channels <= 0 || audio.samples.size() % static_cast<size_t>(audio.channels))
    return Status::Error(path + ": audio to write has no rate, no channels or a partial frame");
  AtomicFile file(path);
  SF_INFO info{};
  info.samplerate = audio.sample_rate_hz;
  info.channels = audio.channels;
  info.format = SF_FORMAT_WAV | SF_FORMAT_PCM_16;
  SNDFILE* f = sf_open(file.temp_path().c_str(), SFM_WRITE, &info);
  if (!f) return Status::Error(path + ": cannot write audio (" + sf_strerror(nullptr) + ")");
  const sf_count_t frames = static_cast<sf_count_t>(audio.samples.size() / static_cast<size_t>(audio.channels));
  const sf_count_t put = sf_writef_short(f, audio.samples.data(), frames);
  sf_close(f);
  if (put != frames) return Status::Error(path + ": audio write failed");
  return file.Commit();
}

}  // namespace articula::io
