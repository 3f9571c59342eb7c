// `articula align`: an audio file aligned with its text (or its phones
// recognised without text), or a recorded session aligned with its
// transcript and every 3D frame labelled with its phone.
#pragma once

#include <string>
#include <vector>

#include "pipeline/core/status.h"
#include "pipeline/speech/aligner.h"

namespace articula::cli {

struct AlignJob {
  std::string input;  // an audio file (WAV, FLAC, OGG, ...) or a session .mcap
  std::string text;   // the words said (audio files; sessions bring a transcript)
  std::string text_source = "--text";  // names the text in errors: "--text" or its file
  bool phonetic = false;  // no text: phone recognition, less reliable
  std::vector<std::string> outputs;  // .TextGrid, .json, .tsv
  std::string visemes = "phones";    // a built-in table or a table file
  std::string picture;               // optional .png: waveform, spectrogram, tiers (first 20 s)
  bool write_partial = false;        // on a failed alignment, write the partial result too
  bool quiet = false;
  speech::AlignerOptions aligner;
};

struct AlignSummary {
  bool session = false;
  double audio_s = 0, compute_s = 0;
  int words = 0, aligned_words = 0, unmatched_words = 0, espeak_words = 0, phones = 0;
  size_t frames = 0;  // 3D frames labelled (sessions)
  std::vector<std::string> warnings;
};

// Checks the job before any work (outputs' extensions and directories, the
// text or transcript mode) and runs it. Every error names the input at
// fault; a failed alignment's message lists the partial result.
Expected<AlignSummary> RunAlign(const AlignJob& job);

bool IsSessionPath(const std::string& path);

}  // namespace articula::cli
