// articula animate --space SPACE.mcap AUDIO (--text "..." | --text-file F) -o OUT.glb [-o DIR/] [options]
#include <cstdio>
#include <string>

#include "clients/cli/animate_job.h"
#include "clients/cli/args.h"
#include "clients/cli/commands.h"

namespace articula::cli {

namespace {

constexpr const char* kHelp =
    "usage: articula animate --space SPACE.mcap AUDIO (--text \"...\" | --text-file FILE) -o OUT.glb [-o DIR/]\n"
    "                        [--fps 25] [--method trajectory|paper] [--picture OUT.png] [--quiet]\n\n"
    "Animates a face from speech: the audio aligned with its text (PocketSphinx, 10 ms), the phones turned\n"
    "into a path through the viseme space, the faces written at --fps (docs/VISEMES.md, \"Synthesis\").\n\n"
    "  --space SPACE.mcap   a viseme space from `articula train`\n"
    "  AUDIO                the speech (WAV, FLAC, OGG, ...; any rate, resampled)\n"
    "  --text, --text-file  the words said\n"
    "  -o OUT.glb           glTF 2.0: the space's mean face, its components as morph targets, their weights\n"
    "                       animated at --fps; OUT.wav beside it with the audio\n"
    "  -o DIR/              a PLY per frame (DIR must not exist or be empty)\n"
    "  --fps F              frames per second (default 25: 4 slots of 10 ms averaged, the paper's blur)\n"
    "  --method M           trajectory (default: phone targets weighted by the space's clusters, closures\n"
    "                       pinned) or paper (the paper's filtered cluster means, the baseline)\n"
    "  --picture OUT.png    a strip of frames with their phones\n"
    "  --quiet              no progress lines\n";

int Fail(const std::string& message) {
  std::fprintf(stderr, "articula animate: error: %s\n", message.c_str());
  return 2;
}

}  // namespace

int AnimateCommand(int argc, char** argv) {
  auto args = ParseArgs(argc, argv, 1, {"--space", "--text", "--text-file", "-o", "--fps", "--method", "--picture"},
                        {"--help", "-h", "--quiet"}, {"-o"});
  if (!args) return Fail(args.message() + " (see articula animate --help)");
  if (args->Has("--help") || args->Has("-h")) {
    std::fputs(kHelp, stdout);
    return 0;
  }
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
  job.method = args->Get("--method", "trajectory");
  job.quiet = args->Has("--quiet");
  auto fps = args->GetDouble("--fps", job.fps);
  if (!fps) return Fail(fps.message());
  job.fps = *fps;
  auto s = RunAnimate(job);
  if (!s) return Fail(s.message());
  std::printf("%.2f s of speech, %d phones: %d frames at %g fps (align %.2f s, path %.1f ms, write %.2f s); wrote",
              s->audio_s, s->phones, s->frames, job.fps, s->align_s, s->path_ms, s->write_s);
  for (const std::string& w : s->written) std::printf(" %s", w.c_str());
  std::printf("\n");
  return 0;
}

}  // namespace articula::cli
