// The aligner against ground truth: sentences spoken by Festival (the
// kal_diphone voice), whose segment times are exact, aligned with their
// text and compared boundary by boundary (speech::CompareBoundaries).
// `articula align --evaluate SENTENCES` prints the figures; tests assert
// the targets (EvaluationTargets) on them.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "pipeline/core/status.h"
#include "pipeline/speech/aligner.h"
#include "pipeline/speech/boundary_errors.h"

namespace articula::cli {

struct EvaluationTargets {
  double max_median_ms = 15;      // median boundary error
  double min_within_30ms = 0.90;  // share of boundaries within 30 ms
};

struct SentenceEvaluation {
  std::string text;
  double audio_s = 0, align_ms = 0;
  speech::BoundarySummary summary;
  std::string error;  // non-empty: the sentence did not align
};

struct Evaluation {
  std::vector<SentenceEvaluation> sentences;
  speech::BoundarySummary total;
  double audio_s = 0, align_s = 0;
  int failed = 0;
  bool MeetsTargets(const EvaluationTargets& t = EvaluationTargets()) const;
};

// `keep_dir` (optional): each sentence's audio (NN.wav), a TextGrid with
// the aligned tiers and Festival's as "reference" (NN.TextGrid, for Praat)
// and a picture of both over the spectrogram (NN.png). `progress` is told each sentence's result.
Expected<Evaluation> EvaluateWithFestival(const std::vector<std::string>& sentences,
                                          const speech::AlignerOptions& options, const std::string& keep_dir,
                                          const std::function<void(int, const SentenceEvaluation&)>& progress);

}  // namespace articula::cli
