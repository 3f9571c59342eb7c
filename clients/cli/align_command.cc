// articula align AUDIO (--text "..." | --text-file FILE | --phonetic) -o OUT
// articula align SESSION.mcap -o OUT
// articula align --evaluate SENTENCES [--keep DIR] [--json]
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "clients/cli/align_evaluation.h"
#include "clients/cli/align_job.h"
#include "clients/cli/args.h"
#include "clients/cli/commands.h"
#include "clients/cli/speech_script.h"
#include "pipeline/core/json_string.h"

namespace articula::cli {

namespace {

constexpr const char* kHelp =
    "usage: articula align AUDIO (--text \"...\" | --text-file FILE) -o OUT [-o OUT2 ...]\n"
    "       articula align AUDIO --phonetic -o OUT\n"
    "       articula align SESSION.mcap -o OUT\n"
    "       articula align --evaluate SENTENCES [--keep DIR] [--json]\n\n"
    "Phone-level forced alignment with PocketSphinx (en-us model): when each word and phone was said,\n"
    "at 10 ms resolution, with optional silences between words. Words missing from the dictionary are\n"
    "pronounced by espeak-ng.\n\n"
    "  AUDIO                   WAV, FLAC, OGG, ... at any rate and channel count\n"
    "  --text \"...\"            the words said\n"
    "  --text-file FILE        the words said, from a UTF-8 file\n"
    "  --phonetic              no text: recognise phones (less reliable; no words)\n"
    "  SESSION.mcap            a recorded session: its audio aligned with its transcript, and every\n"
    "                          3D frame labelled with its phone and viseme\n"
    "  -o OUT                  .TextGrid (Praat: words, phones, visemes), .json, .tsv; repeatable\n"
    "  --visemes TABLE         phones (default: one class per phone), lipsync15, or a table file\n"
    "                          (docs/SPEECH.md)\n"
    "  --picture OUT.png       the waveform, spectrogram and tiers of the first 20 s, to check by eye\n"
    "  --partial               when the text does not match the audio, write the partial result\n"
    "                          anyway (\"complete\": false); the exit code stays 2\n"
    "  --model DIR             PocketSphinx model directory (default /usr/share/pocketsphinx/model/en-us)\n"
    "  --dictionary FILE       pronunciation dictionary (default: the model's cmudict-en-us.dict)\n"
    "  --evaluate SENTENCES    synthesise each line with Festival, align it, and compare the phone\n"
    "                          boundaries with Festival's (targets: median <= 15 ms, >= 90% within\n"
    "                          30 ms); exit code 0 when met, 1 when not\n"
    "  --keep DIR              (--evaluate) keep each sentence's WAV, a TextGrid with Festival's\n"
    "                          phones as a 'reference' tier, and its picture (.png)\n"
    "  --quiet                 no progress lines\n\n"
    "exit codes: 0 done, 2 bad input or a text that does not match the audio, 1 internal error\n";

int Fail(const std::string& message) {
  std::fprintf(stderr, "articula align: error: %s\n", message.c_str());
  return 2;
}

int Evaluate(const Args& args, const speech::AlignerOptions& options) {
  auto sentences = ReadSentences(args.Get("--evaluate"));
  if (!sentences) return Fail(sentences.message());
  const bool json = args.Has("--json"), quiet = args.Has("--quiet");
  auto ev = EvaluateWithFestival(*sentences, options, args.Get("--keep"), [&](int i, const SentenceEvaluation& s) {
    if (quiet || json) return;
    if (!s.error.empty())
      std::fprintf(stderr, "[evaluate] %2d  FAILED: %s\n", i + 1, s.error.c_str());
    else
      std::fprintf(stderr, "[evaluate] %2d  %.2f s  aligned in %3.0f ms  %2d/%2d boundaries  median %4.1f ms  within 30 ms %3.0f%%  %s\n",
                   i + 1, s.audio_s, s.align_ms, s.summary.found, s.summary.boundaries, s.summary.median_abs_ms,
                   100 * s.summary.within_30ms, s.text.c_str());
  });
  if (!ev) return Fail(ev.message());
  const auto& t = ev->total;
  const EvaluationTargets targets;
  if (json) {
    std::printf("{\"sentences\": %zu, \"failed\": %d, \"boundaries\": %d, \"found\": %d, \"median_abs_ms\": %.2f, "
                "\"mean_ms\": %.2f, \"p90_abs_ms\": %.2f, \"within_20ms\": %.4f, \"within_30ms\": %.4f, "
                "\"audio_s\": %.2f, \"align_s\": %.3f, \"real_time_factor\": %.4f, \"targets_met\": %s}\n",
                ev->sentences.size(), ev->failed, t.boundaries, t.found, t.median_abs_ms, t.mean_ms, t.p90_abs_ms,
                t.within_20ms, t.within_30ms, ev->audio_s, ev->align_s, ev->align_s / ev->audio_s,
                ev->MeetsTargets(targets) ? "true" : "false");
  } else {
    std::printf("%zu sentences (%d failed), %.1f s of speech aligned in %.2f s (%.3fx real time)\n",
                ev->sentences.size(), ev->failed, ev->audio_s, ev->align_s, ev->align_s / ev->audio_s);
    std::printf("boundaries: %d, found %d (matched by time overlap)\n", t.boundaries, t.found);
    std::printf("median error %.1f ms (target <= %.0f), mean %+.1f ms, 90th percentile %.1f ms\n", t.median_abs_ms,
                targets.max_median_ms, t.mean_ms, t.p90_abs_ms);
    std::printf("within 20 ms %.1f%%, within 30 ms %.1f%% (target >= %.0f%%)\n", 100 * t.within_20ms,
                100 * t.within_30ms, 100 * targets.min_within_30ms);
    std::printf("targets %s\n", ev->MeetsTargets(targets) ? "met" : "NOT met");
  }
  return ev->MeetsTargets(targets) ? 0 : 1;
}

}  // namespace

int AlignCommand(int argc, char** argv) {
  auto args = ParseArgs(argc, argv, 1,
                        {"--text", "--text-file", "-o", "--visemes", "--model", "--dictionary", "--evaluate", "--keep", "--picture"},
                        {"--help", "-h", "--quiet", "--phonetic", "--partial", "--json"}, {"-o"});
  if (!args) return Fail(args.message() + " (see articula align --help)");
  if (args->Has("--help") || args->Has("-h")) {
    std::fputs(kHelp, stdout);
    return 0;
  }
  speech::AlignerOptions options;
  if (args->Has("--model")) options.model_dir = args->Get("--model");
  options.dictionary = args->Get("--dictionary");
  if (args->Has("--evaluate")) {
    if (!args->positional.empty() || args->Has("-o")) return Fail("--evaluate takes a sentence file, no AUDIO or -o");
    for (const char* other : {"--text", "--text-file", "--phonetic", "--partial", "--picture", "--visemes"})
      if (args->Has(other)) return Fail(std::string(other) + " does not apply to --evaluate");
    return Evaluate(*args, options);
  }
  for (const char* only : {"--keep", "--json"})
    if (args->Has(only)) return Fail(std::string(only) + " applies only to --evaluate");
  if (args->positional.size() != 1)
    return Fail(args->positional.empty() ? "no AUDIO or SESSION.mcap given (see articula align --help)"
                                         : "one AUDIO or SESSION.mcap at a time");
  AlignJob job;
  job.input = args->positional[0];
  job.outputs = args->All("-o");
  job.phonetic = args->Has("--phonetic");
  job.write_partial = args->Has("--partial");
  job.quiet = args->Has("--quiet");
  job.aligner = options;
  if (args->Has("--visemes")) job.visemes = args->Get("--visemes");
  job.picture = args->Get("--picture");
  if (args->Has("--text") && args->Has("--text-file")) return Fail("give --text or --text-file, not both");
  if (job.phonetic && (args->Has("--text") || args->Has("--text-file")))
    return Fail("--phonetic is for audio without text; drop it or the text");
  if (args->Has("--text")) {
    job.text = args->Get("--text");
    if (job.text.find_first_not_of(" \t\r\n") == std::string::npos) return Fail("--text: empty text");
  }
  if (args->Has("--text-file")) {
    auto t = ReadTextFile(args->Get("--text-file"));
    if (!t) return Fail(t.message());
    job.text = *t;
    job.text_source = args->Get("--text-file");
    if (job.text.find_first_not_of(" \t\r\n") == std::string::npos)
      return Fail(args->Get("--text-file") + ": empty text");
  }
  auto summary = RunAlign(job);
  if (!summary) return Fail(summary.message());
  for (const std::string& w : summary->warnings) std::fprintf(stderr, "articula align: warning: %s\n", w.c_str());
  if (summary->session)
    std::printf("%s: %.2f s of audio, %d of %d words aligned (%d unmatched), %d phones, %zu 3D frames labelled, in %.2f s\n",
                job.input.c_str(), summary->audio_s, summary->aligned_words, summary->words, summary->unmatched_words,
                summary->phones, summary->frames, summary->compute_s);
  else if (job.phonetic)
    std::printf("%s: %.2f s of audio, %d phones recognised (no text), in %.2f s\n", job.input.c_str(), summary->audio_s,
                summary->phones, summary->compute_s);
  else
    std::printf("%s: %.2f s of audio, %d words (%d pronounced by espeak-ng, %d unmatched), %d phones, in %.2f s\n",
                job.input.c_str(), summary->audio_s, summary->words, summary->espeak_words, summary->unmatched_words,
                summary->phones, summary->compute_s);
  return 0;
}

}  // namespace articula::cli
