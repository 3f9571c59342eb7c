// Sound (and what is said) recorded alongside the camera: a microphone on a
// live rig, or a replayed session's own audio and transcript. The recorder
// drains it into the session it writes; it is no part of the frame path, so
// its blocks may be allocated and queued behind a lock.
#pragma once

#include "pipeline/io/session.h"

namespace articula::drivers {

class AudioSource {
 public:
  virtual ~AudioSource() = default;
  // The next audio block that arrived, moved into *out; false when none is
  // waiting. Never blocks.
  virtual bool TakeAudio(io::AudioBlock* out) = 0;
  // Likewise for transcript entries (a replayed session's).
  virtual bool TakeTranscript(io::TranscriptEntry* /*out*/) { return false; }
};

}  // namespace articula::drivers
