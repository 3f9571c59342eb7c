// What a recorded session holds for speech alignment: its audio channel as
// one track, its transcript, and the time span of each 3D frame (grouped and
// numbered as session_depth groups them, nothing decoded).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "pipeline/core/status.h"
#include "pipeline/io/session.h"
#include "pipeline/io/wav_io.h"
#include "pipeline/speech/frame_labels.h"

namespace articula::reconstruct {

struct SessionSpeech {
  io::Audio audio;          // the /audio blocks placed by first_sample; gaps are zeros
  int64_t origin_ns = 0;    // session time of the track's first sample
  uint64_t audio_gap_samples = 0;  // samples missing between blocks (filled with zeros)
  std::vector<io::TranscriptEntry> transcript;
  std::vector<speech::FrameSpan> frames;
  int pattern_count = 0;
  std::string warning;  // a truncated session: what was lost (read up to the cut)
};

// Fails naming the session on a file that is not a session, without a rig
// description, without audio, or with audio blocks whose rate or channel
// count changes.
Expected<SessionSpeech> ReadSessionSpeech(const std::string& path);

}  // namespace articula::reconstruct
