// A recorded session's 3D frames labelled with the phone spoken: its audio
// aligned with its transcript (speech/transcript_alignment.h) and each 3D
// frame given the phone at the middle of its exposures. A frame counts as
// inside aligned speech when it lies within `speech_margin_s` of a word
// that was placed and sounds like itself; the rest (long pauses, entries
// that did not align, audio without transcript) is outside, for a trainer
// to count and leave out.
#pragma once

#include <string>
#include <vector>

#include "pipeline/core/status.h"
#include "pipeline/reconstruct/session_speech.h"
#include "pipeline/speech/aligner.h"
#include "pipeline/speech/frame_labels.h"
#include "pipeline/speech/viseme_table.h"

namespace articula::reconstruct {

struct SessionLabelOptions {
  double speech_margin_s = 0.2;  // silence kept before and after placed words
};

struct SessionLabelling {
  bool has_transcript = false;       // false: nothing aligned, every frame outside speech
  speech::Alignment alignment;
  std::vector<speech::FrameLabel> labels;  // every 3D frame, in order
  std::vector<bool> in_speech;             // per label
  std::vector<std::string> warnings, problems;  // the transcript alignment's (problems: entries not aligned)
  double audio_s = 0;
};

// Fails naming the session on a file that is not a session or has no audio.
Expected<SessionLabelling> LabelSession(const std::string& path, speech::Aligner& aligner,
                                        const speech::VisemeTable& visemes, const SessionLabelOptions& options = {});

}  // namespace articula::reconstruct
