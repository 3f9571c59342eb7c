// articula register SESSION... [--reference SESSION:FRAME] -o OUT.mcap [--preview DIR]
#include <cstdio>
#include <string>

#include "clients/cli/args.h"
#include "clients/cli/commands.h"
#include "clients/cli/register_session.h"

namespace articula::cli {

namespace {

constexpr const char* kHelp =
    "usage: articula register SESSION.mcap... [--reference SESSION:FRAME] -o OUT.mcap [--preview DIR]\n\n"
    "Registers every 3D frame of every session to one reference face: markers tracked, head pose,\n"
    "teeth and tongue removed, holes filled, optical flow to the reference; writes per frame the pose,\n"
    "the flow and the shape and texture vectors on the reference mesh (docs/FORMATS.md,\n"
    "\"Registered sequences\").\n\n"
    "  SESSION.mcap            recorded sessions of one rig and one face\n"
    "  --reference S:F         the reference: 3D frame F of session S (default: the first session's frame 0)\n"
    "  -o OUT.mcap             the registered sequence (written whole or not at all)\n"
    "  --preview DIR           pictures to check it by eye: the reference texture mapped onto frames,\n"
    "                          flow fields, marker tracks, the common crop\n"
    "  --preview-every N       a picture every N 3D frames (default 40: one a second)\n"
    "  --vertex-step N         a reference vertex every N cells of 0.5 mm (default 2)\n"
    "  --quiet                 no progress lines\n";

int Fail(const std::string& message) {
  std::fprintf(stderr, "articula register: error: %s\n", message.c_str());
  return 2;
}

}  // namespace

int RegisterCommand(int argc, char** argv) {
  auto args = ParseArgs(argc, argv, 1, {"--reference", "-o", "--preview", "--preview-every", "--vertex-step"},
                        {"--help", "-h", "--quiet"}, {});
  if (!args) return Fail(args.message() + " (see articula register --help)");
  if (args->Has("--help") || args->Has("-h")) {
    std::fputs(kHelp, stdout);
    return 0;
  }
  RegisterJob job;
  job.sessions = args->positional;
  if (job.sessions.empty()) return Fail("no sessions given (see articula register --help)");
  if (!args->Has("-o")) return Fail("missing -o OUT.mcap");
  job.output = args->Get("-o");
  job.preview_dir = args->Get("--preview");
  job.quiet = args->Has("--quiet");
  if (args->Has("--reference"))
    if (Status s = ParseReference(args->Get("--reference"), &job); !s) return Fail(s.message());
  auto pictures = args->GetInt("--preview-every", job.preview_every);
  if (!pictures) return Fail(pictures.message());
  job.preview_every = *pictures;
  if (job.preview_every < 1) return Fail("--preview-every: expected a positive number");
  auto step = args->GetInt("--vertex-step", job.options.vertex_step);
  if (!step) return Fail(step.message());
  job.options.vertex_step = *step;
  auto summary = RegisterSessions(job);
  if (!summary) return Fail(summary.message());
  for (const auto& s : summary->sessions) {
    std::printf("%s: %llu of %llu 3D frames registered (%llu failed, markers found afresh %llu times)\n",
                s.session.c_str(), static_cast<unsigned long long>(s.registered),
                static_cast<unsigned long long>(s.frames), static_cast<unsigned long long>(s.failed),
                static_cast<unsigned long long>(s.reacquired));
    if (!s.first_failure.empty()) std::printf("  first failure: %s\n", s.first_failure.c_str());
  }
  const auto& t = summary->mean_ms;
  std::printf("%zu reference vertices, %zu in the common crop; %.1f%% placed per frame; %.1f ms per frame "
              "(track %.1f, pose %.1f, preprocess %.1f, map %.1f, flow %.1f, sample %.1f); wrote %s\n",
              summary->vertices, summary->vertices_in_crop, 100 * summary->valid_vertex_fraction, t.total(),
              t.track_ms, t.rigid_ms, t.preprocess_ms, t.map_ms, t.flow_ms, t.sample_ms, job.output.c_str());
  return 0;
}

}  // namespace articula::cli
