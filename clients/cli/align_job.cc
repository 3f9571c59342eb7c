#include "clients/cli/align_job.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <span>

#include <opencv2/imgcodecs.hpp>

#include "clients/cli/align_picture.h"
#include "pipeline/reconstruct/session_speech.h"
#include "pipeline/io/atomic_file.h"
#include "pipeline/speech/alignment_format.h"
#include "pipeline/speech/frame_labels.h"
#include "pipeline/speech/resample.h"
#include "pipeline/speech/text_words.h"
#include "pipeline/speech/transcript_alignment.h"
#include "pipeline/speech/viseme_table.h"

namespace articula::cli {

namespace fs = std::filesystem;

namespace {

std::string Seconds(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f s", s);
  return buf;
}

Status CheckDirectory(const std::string& path) {
  const fs::path dir = fs::path(path).parent_path();
  if (!dir.empty() && !fs::is_directory(dir)) return Status::Error(path + ": directory " + dir.string() + " does not exist");
  return Status::Ok();
}

Status CheckOutputs(const std::vector<std::string>& outputs) {
  if (outputs.empty()) return Status::Error("missing -o OUT (.TextGrid, .json or .tsv)");
  for (const std::string& o : outputs) {
    if (speech::AlignmentFormatOf(o).empty())
      return Status::Error(o + ": unknown output format (expected .TextGrid, .json or .tsv)");
    if (Status s = CheckDirectory(o); !s) return s;
  }
  return Status::Ok();
}

// The words placed before a failure, for the error message.
std::string PartialText(const speech::Alignment& partial) {
  std::string s;
  size_t shown = 0;
  for (const speech::AlignedWord& w : partial.words) {
    if (++shown > 12) {
      s += " ...";
      break;
    }
    char buf[64];
    std::snprintf(buf, sizeof buf, " %.2f-%.2f", w.start_s, w.end_s);
    s += " '" + w.text + "'" + buf + (w.matched ? "" : " (unmatched)");
  }
  return s.empty() ? "no word placed" : "placed:" + s;
}

void Count(const speech::Alignment& a, AlignSummary* s) {
  s->aligned_words = static_cast<int>(a.words.size());
  s->words = static_cast<int>(a.words.size() + a.unaligned_words.size());
  for (const speech::AlignedWord& w : a.words) {
    s->unmatched_words += w.matched ? 0 : 1;
    s->espeak_words += w.source == "espeak-ng" ? 1 : 0;
  }
  for (const speech::AlignedPhone& p : a.phones) s->phones += p.phone == "SIL" ? 0 : 1;
}

// Every output (and the picture) goes to a temporary first; they are
// renamed only when all were written, so a failure leaves none behind.
Status WriteAll(const AlignJob& job, const speech::AlignmentDocument& doc, std::span<const int16_t> audio) {
  std::vector<io::AtomicFile> files;
  for (const std::string& o : job.outputs) {
    auto text = speech::RenderAlignment(doc, o);
    if (!text) return text.status();
    files.emplace_back(o);
    std::ofstream out(files.back().temp_path(), std::ios::binary);
    out << *text;
    if (!out.flush()) return Status::Error(o + ": cannot write (is its directory writable?)");
  }
  if (!job.picture.empty()) {
    AlignmentPictureOptions picture;
    picture.visemes = doc.visemes;
    files.emplace_back(job.picture);
    if (!cv::imwrite(files.back().temp_path(), RenderAlignmentPicture(audio, *doc.alignment, picture)))
      return Status::Error(job.picture + ": cannot write the picture (is its directory writable?)");
  }
  for (io::AtomicFile& f : files)
    if (Status s = f.Commit(); !s) return s;
  return Status::Ok();
}

}  // namespace

bool IsSessionPath(const std::string& path) {
  return path.size() > 5 && path.compare(path.size() - 5, 5, ".mcap") == 0;
}

Expected<AlignSummary> RunAlign(const AlignJob& job) {
  if (Status s = CheckOutputs(job.outputs); !s) return s;
  if (!job.picture.empty()) {
    if (job.picture.size() < 5 || job.picture.compare(job.picture.size() - 4, 4, ".png") != 0)
      return Status::Error(job.picture + ": --picture expects a .png path");
    if (Status s = CheckDirectory(job.picture); !s) return s;
  }
  auto visemes = speech::VisemeTable::Load(job.visemes);
  if (!visemes) return visemes.status();
  const bool session = IsSessionPath(job.input);
  if (session && (!job.text.empty() || job.phonetic))
    return Status::Error(job.input + ": a session is aligned with its own transcript (no --text, --text-file or --phonetic)");
  if (!session && job.text.empty() && !job.phonetic)
    return Status::Error("no text: give --text \"...\" or --text-file FILE (or --phonetic to recognise phones without text)");
  const auto t0 = std::chrono::steady_clock::now();
  AlignSummary summary;
  summary.session = session;
  const auto say = [&](const std::string& line) {
    if (!job.quiet) std::fprintf(stderr, "[align] %s\n", line.c_str());
  };

  // The audio, at 16 kHz mono, and (sessions) the transcript and frames.
  reconstruct::SessionSpeech rec;
  io::Audio audio;
  if (session) {
    auto r = reconstruct::ReadSessionSpeech(job.input);
    if (!r) return r.status();
    rec = std::move(*r);
    audio = std::move(rec.audio);
    if (!rec.warning.empty()) summary.warnings.push_back(job.input + ": " + rec.warning);
    if (rec.audio_gap_samples > 0)
      summary.warnings.push_back(job.input + ": " + std::to_string(rec.audio_gap_samples) +
                                 " audio samples missing between blocks, filled with silence");
  } else {
    auto a = io::ReadAudio(job.input);
    if (!a) return a.status();
    audio = std::move(*a);
  }
  auto mono = speech::ToMono(audio);
  if (!mono) return Status::Error(job.input + ": " + mono.message());
  summary.audio_s = static_cast<double>(mono->size()) / speech::kRecognitionRateHz;
  say(job.input + ": " + Seconds(summary.audio_s) + " of audio (" + std::to_string(audio.sample_rate_hz) + " Hz, " +
      std::to_string(audio.channels) + (audio.channels == 1 ? " channel)" : " channels)"));
  audio = io::Audio();  // the 16 kHz copy is all that is needed now

  auto aligner = speech::Aligner::Create(job.aligner);
  if (!aligner) return aligner.status();

  speech::Alignment alignment;
  speech::AlignmentDocument doc;
  doc.source = job.input;
  doc.visemes = &*visemes;
  std::vector<speech::FrameLabel> labels;
  if (session) {
    std::vector<speech::TimedText> entries;
    for (const io::TranscriptEntry& e : rec.transcript)
      entries.push_back({e.text, static_cast<double>(e.start_ns - rec.origin_ns) * 1e-9,
                         static_cast<double>(e.end_ns - rec.origin_ns) * 1e-9});
    if (entries.empty()) {
      summary.warnings.push_back(job.input + ": no transcript; phones recognised without text (less reliable)");
      auto r = (*aligner)->RecognizePhones(*mono);
      if (!r) return r.status();
      alignment = std::move(*r);
    } else {
      say(std::to_string(entries.size()) + " transcript entries, " + std::to_string(rec.frames.size()) + " 3D frames");
      auto r = speech::AlignTranscript(**aligner, *mono, entries);
      if (!r) return Status::Error(job.input + ": " + r.message());
      alignment = std::move(r->alignment);
      for (const std::string& w : r->warnings) summary.warnings.push_back(job.input + ": " + w);
      for (const std::string& p : r->problems) {
        doc.complete = false;
        if (!doc.problem.empty()) doc.problem += "; ";
        doc.problem += p;
      }
    }
    labels = speech::LabelFrames(alignment, rec.origin_ns, rec.frames, *visemes);
    doc.frames = &labels;
    doc.origin_ns = rec.origin_ns;
    summary.frames = labels.size();
  } else if (job.phonetic) {
    auto r = (*aligner)->RecognizePhones(*mono);
    if (!r) return Status::Error(job.input + ": " + r.message());
    alignment = std::move(*r);
    summary.warnings.push_back("phones recognised without text: less reliable than an alignment with the words");
  } else {
    if (auto words = speech::SplitWords(job.text); !words) {
      std::string m = words.message();
      if (m.rfind("text: ", 0) == 0) m = m.substr(6);
      return Status::Error(job.text_source + ": " + m);
    }
    speech::Alignment partial;
    auto r = (*aligner)->Align(*mono, job.text, &partial);
    if (!r) {
      const bool mismatch = !partial.words.empty() || !partial.unaligned_words.empty();
      if (!mismatch) return Status::Error(job.input + ": " + r.message());
      if (job.write_partial) {
        doc.alignment = &partial;
        doc.complete = false;
        doc.problem = r.message();
        if (Status s = WriteAll(job, doc, *mono); !s) return s;
      }
      return Status::Error(job.input + ": " + r.message() + "; " + PartialText(partial) +
                           (job.write_partial ? " (partial result written)" : " (--partial writes it)"));
    }
    alignment = std::move(*r);
  }
  doc.alignment = &alignment;
  Count(alignment, &summary);
  for (const speech::AlignedWord& w : alignment.words)
    if (!w.matched)
      summary.warnings.push_back("'" + w.text + "' at " + Seconds(w.start_s) + " does not sound as written (fit " +
                                 std::to_string(static_cast<int>(w.fit_per_frame)) + " per frame)");
  if (!doc.complete && !job.write_partial)
    return Status::Error(job.input + ": " + doc.problem + " (--partial writes the rest)");
  if (Status s = WriteAll(job, doc, *mono); !s) return s;
  summary.compute_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!doc.complete) return Status::Error(job.input + ": " + doc.problem + " (partial result written)");
  return summary;
}

}  // namespace articula::cli
