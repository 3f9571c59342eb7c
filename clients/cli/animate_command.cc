// articula animate --space SPACE.mcap AUDIO (--text "..." | --text-file F) -o OUT.glb [-o DIR/] [options]
#include <cstdio>
#include <string>

#include "clients/cli/animate_job.h"
#include "clients/cli/args.h"
#include "clients/cli/commands.h"
#include "clients/cli/speech_script.h"
#include "pipeline/model/viseme_space_file.h"
#include "pipeline/synth/animation_evaluation.h"

namespace articula::cli {

namespace {

constexpr const char* kHelp =
    "usage: articula animate --space SPACE.mcap AUDIO (--text \"...\" | --text-file FILE) -o OUT.glb [-o DIR/]\n"
    "                        [--fps 25] [--method dominance|trajectory|paper] [--picture OUT.png] [--video OUT.mp4] [--quiet]\n\n"
    "Animates a face from speech: the audio aligned with its text (PocketSphinx, 10 ms), the phones turned\n"
    "into a path through the viseme space, the faces written at --fps (docs/VISEMES.md, \"Synthesis\").\n\n"
    "  --space SPACE.mcap   a viseme space from `articula train`\n"
    "  AUDIO                the speech (WAV, FLAC, OGG, ...; any rate, resampled)\n"
    "  --text, --text-file  the words said\n"
    "  -o OUT.glb           glTF 2.0: the space's mean face, its components as morph targets, their weights\n"
    "                       animated at --fps; OUT.wav beside it with the audio\n"
    "  -o DIR/              a PLY per frame (DIR must not exist or be empty)\n"
    "  --fps F              frames per second (default 25: 4 slots of 10 ms averaged, the paper's blur)\n"
    "  --method M           dominance (default: coarticulation by dominance, targets and rates learned from\n"
    "                       the space's training frames, closures held to their core), trajectory (a smooth\n"
    "                       path through the phones' core means weighted by their clusters) or paper (the\n"
    "                       paper's filtered cluster means, the baseline)\n"
    "  --picture OUT.png    a strip of frames with their phones, and the lip gap over the phone tier\n"
    "  --video OUT.mp4      the shaded face with the phones under it and the audio (needs Debian's ffmpeg)\n"
    "  --quiet              no progress lines\n\n"
    "usage: articula animate --evaluate SENTENCES --space SPACE.mcap --truth GROUND_TRUTH_DIR\n"
    "                        [--voices kal_diphone,ked_diphone] [--fps 25]\n\n"
    "Scores the methods on the virtual rig: each sentence (one per line) spoken by Festival in each voice,\n"
    "aligned, animated, and compared with where the head model puts every reference vertex (the space's\n"
    "reference frame's truth from `articula simulate --ground-truth`): lip vertex error (LVE), mouth error,\n"
    "lip gap RMS and correlation, /p b m/ closed; and, for reference, the space's own training frames against\n"
    "their truth, and the true frames projected into the space (oracle).\n";

int Fail(const std::string& message) {
  std::fprintf(stderr, "articula animate: error: %s\n", message.c_str());
  return 2;
}

std::vector<std::string> SplitComma(const std::string& s) {
  std::vector<std::string> out;
  size_t start = 0;
  while (start <= s.size()) {
    const size_t end = s.find(',', start);
    out.push_back(s.substr(start, end == std::string::npos ? std::string::npos : end - start));
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return out;
}

void PrintScore(const char* method, const synth::AnimationScore& s) {
  std::printf("  %-10s LVE %5.2f mm  mouth %5.2f mm  lip gap RMS %5.2f mm  r %5.3f  closed %2d/%-2d (truth %2d)  max %.1f sd%s\n",
              method, s.lve_mm, s.mouth_mm, s.aperture_rms_mm, s.aperture_r, s.closed, s.bilabials, s.truth_closed,
              s.max_sd, s.finite ? "" : "  NOT FINITE");
}

int Evaluate(const Args& args) {
  if (!args.Has("--space") || !args.Has("--truth"))
    return Fail("--evaluate needs --space SPACE.mcap and --truth GROUND_TRUTH_DIR");
  auto sentences = ReadSentences(args.Get("--evaluate"));
  if (!sentences) return Fail(sentences.message());
  auto space = model::ReadVisemeSpace(args.Get("--space"));
  if (!space) return Fail("--space " + space.message());
  auto reference = synth::ReadReferenceTruth(args.Get("--truth"), space->reference.frame_index());
  if (!reference) return Fail("--truth " + reference.message());
  const sim::HeadModel head;
  auto truth = synth::SpaceVertexTruth(*space, head, *reference);
  if (!truth) return Fail("--truth " + args.Get("--truth") + ": " + truth.message());
  synth::EvaluationOptions options;
  if (args.Has("--voices")) options.voices = SplitComma(args.Get("--voices"));
  auto fps = args.GetDouble("--fps", options.fps);
  if (!fps) return Fail(fps.message());
  options.fps = *fps;
  std::fprintf(stderr, "[evaluate] %zu of %zu shape vertices have a material point on the truth\n", truth->known(),
               space->vertices.size());
  auto training = synth::ScoreTrainingFrames(*space, *truth, args.Get("--truth"));
  if (!training) return Fail("--truth " + training.message());
  std::printf("the space's own training frames against their truth (%d frames):\n"
              "  training   LVE %5.2f mm  mouth %5.2f mm  lip gap RMS %5.2f mm  r %5.3f\n",
              training->frames, training->lve_mm, training->mouth_mm, training->aperture_rms_mm, training->aperture_r);
  auto scores = synth::EvaluateAnimation(*space, *truth, *sentences, options, [](const synth::SentenceScore& s) {
    std::printf("%s (%s, %.2f s)\n", s.text.c_str(), s.voice.c_str(), s.audio_s);
    PrintScore("paper", s.paper);
    PrintScore("trajectory", s.trajectory);
    PrintScore("dominance", s.dominance);
    PrintScore("oracle", s.oracle);
    std::fflush(stdout);
  });
  if (!scores) return Fail(scores.message());
  for (const std::string& voice : options.voices) {
    const synth::SentenceScore all = synth::CombineVoice(*scores, voice);
    std::printf("all sentences, voice %s:\n", voice.c_str());
    PrintScore("paper", all.paper);
    PrintScore("trajectory", all.trajectory);
    PrintScore("dominance", all.dominance);
    PrintScore("oracle", all.oracle);
  }
  return 0;
}

}  // namespace

int AnimateCommand(int argc, char** argv) {
  auto args = ParseArgs(argc, argv, 1,
                        {"--space", "--text", "--text-file", "-o", "--fps", "--method", "--picture", "--video", "--evaluate",
                         "--truth", "--voices"},
                        {"--help", "-h", "--quiet"}, {"-o"});
  if (!args) return Fail(args.message() + " (see articula animate --help)");
  if (args->Has("--help") || args->Has("-h")) {
    std::fputs(kHelp, stdout);
    return 0;
  }
  if (args->Has("--evaluate")) return Evaluate(*args);
  AnimateJob job;
  if (!args->Has("--space")) return Fail("missing --space SPACE.mcap");
  job.space = args->Get("--space");
  if (args->positional.size() != 1) return Fail("expected one audio file (see articula animate --help)");
  job.audio = args->positional[0];
  if (args->Has("--text") && args->Has("--text-file")) return Fail("give --text or --text-file, not both");
  if (args->Has("--text-file")) {
    auto t = ReadTextFile(args->Get("--text-file"));
    if (!t) return Fail(t.message());
    job.text = *t;
    job.text_source = args->Get("--text-file");
  } else {
    job.text = args->Get("--text");
  }
  job.outputs = args->All("-o");
  job.picture = args->Get("--picture");
  job.video = args->Get("--video");
  job.method = args->Get("--method", "dominance");
  job.quiet = args->Has("--quiet");
  auto fps = args->GetDouble("--fps", job.fps);
  if (!fps) return Fail(fps.message());
  job.fps = *fps;
  auto s = RunAnimate(job);
  if (!s) return Fail(s.message());
  std::printf("%.2f s of speech, %d phones: %d frames at %g fps, lips closed on %d of %d /p b m/ (align %.2f s, "
              "path %.1f ms, write %.2f s); wrote",
              s->audio_s, s->phones, s->frames, job.fps, s->closed, s->bilabials, s->align_s, s->path_ms, s->write_s);
  for (const std::string& w : s->written) std::printf(" %s", w.c_str());
  std::printf("\n");
  return 0;
}

}  // namespace articula::cli
