#include "clients/cli/align_evaluation.h"

#include <chrono>
#include <cstdio>
#include <filesystem>

#include "clients/cli/align_picture.h"
#include "pipeline/speech/festival.h"
#include "pipeline/speech/alignment_format.h"
#include "pipeline/speech/resample.h"
#include "pipeline/speech/viseme_table.h"

namespace articula::cli {

bool Evaluation::MeetsTargets(const EvaluationTargets& t) const {
  return failed == 0 && total.found > 0 && total.median_abs_ms <= t.max_median_ms &&
         total.within_30ms >= t.min_within_30ms;
}

Expected<Evaluation> EvaluateWithFestival(const std::vector<std::string>& sentences,
                                          const speech::AlignerOptions& options, const std::string& keep_dir,
                                          const std::function<void(int, const SentenceEvaluation&)>& progress) {
  auto aligner = speech::Aligner::Create(options);
  if (!aligner) return aligner.status();
  auto visemes = speech::VisemeTable::Load("phones");
  if (!visemes) return visemes.status();
  if (!keep_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(keep_dir, ec);
    if (ec) return Status::Error(keep_dir + ": cannot create directory (" + ec.message() + ")");
  }
  Evaluation ev;
  speech::BoundaryErrors all;
  for (size_t i = 0; i < sentences.size(); ++i) {
    auto u = speech::Synthesize(sentences[i]);
    if (!u) return Status::Error("sentence " + std::to_string(i + 1) + ": " + u.message());
    auto mono = speech::ToMono(u->audio);
    if (!mono) return Status::Error("sentence " + std::to_string(i + 1) + ": " + mono.message());
    SentenceEvaluation s;
    s.text = sentences[i];
    s.audio_s = u->audio.duration_s();
    const auto t0 = std::chrono::steady_clock::now();
    auto a = (*aligner)->Align(*mono, sentences[i]);
    s.align_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    ev.audio_s += s.audio_s;
    ev.align_s += s.align_ms / 1000;
    if (!a) {
      s.error = a.message();
      ++ev.failed;
    } else {
      const speech::BoundaryErrors e = speech::CompareBoundaries(u->phones, *a);
      s.summary = speech::Summarize(e);
      all.Add(e);
      if (!keep_dir.empty()) {
        char name[32];
        std::snprintf(name, sizeof name, "/%02zu", i + 1);
        if (Status w = io::WriteWav(u->audio, keep_dir + name + ".wav"); !w) return w;
        speech::AlignmentDocument doc;
        doc.source = std::string(name + 1) + ".wav";
        doc.alignment = &*a;
        doc.visemes = &*visemes;
        doc.reference = &u->phones;
        if (Status w = speech::WriteAlignment(doc, keep_dir + name + ".TextGrid"); !w) return w;
        AlignmentPictureOptions picture;
        picture.visemes = &*visemes;
        picture.reference = &u->phones;
        if (Status w = WriteAlignmentPicture(keep_dir + name + ".png", *mono, *a, picture); !w) return w;
      }
    }
    if (progress) progress(static_cast<int>(i), s);
    ev.sentences.push_back(std::move(s));
  }
  ev.total = speech::Summarize(all);
  return ev;
}

}  // namespace articula::cli
