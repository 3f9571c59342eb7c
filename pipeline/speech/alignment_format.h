// Alignments as files, chosen by extension (docs/FORMATS.md "Alignments"):
//   .TextGrid  Praat, long text format: interval tiers "words", "phones"
//              and "visemes", each covering the whole recording (empty
//              word intervals in silence)
//   .json      words, phones (with viseme classes) and, for a session,
//              one label per 3D frame
//   .tsv       one row per interval "tier start_s end_s label", or for a
//              session one row per 3D frame
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "pipeline/core/status.h"
#include "pipeline/speech/alignment.h"
#include "pipeline/speech/frame_labels.h"
#include "pipeline/speech/phone_timeline.h"
#include "pipeline/speech/viseme_table.h"

namespace articula::speech {

struct AlignmentDocument {
  std::string source;  // the audio file or session it came from
  const Alignment* alignment = nullptr;
  const VisemeTable* visemes = nullptr;
  bool complete = true;          // false: a failed alignment's partial result
  std::string problem;           // why it is incomplete
  // A session's labels (empty otherwise) and the session time of t = 0.
  const std::vector<FrameLabel>* frames = nullptr;
  int64_t origin_ns = 0;
  // A reference timeline to compare by eye (the evaluation's Festival
  // phones): one more TextGrid tier, "reference".
  const std::vector<Phone>* reference = nullptr;
};

// ".TextGrid", ".json" or ".tsv" (case as written); "" otherwise.
std::string AlignmentFormatOf(const std::string& path);

std::string ToTextGrid(const AlignmentDocument& doc);
std::string ToJson(const AlignmentDocument& doc);
std::string ToTsv(const AlignmentDocument& doc);

// The file text for the format `path`'s extension names. Fails naming the
// path on an unknown extension.
Expected<std::string> RenderAlignment(const AlignmentDocument& doc, const std::string& path);

// Writes it atomically. Fails naming the path on an unknown extension or a
// write error.
Status WriteAlignment(const AlignmentDocument& doc, const std::string& path);

}  // namespace articula::speech
