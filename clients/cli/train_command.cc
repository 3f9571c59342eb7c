// articula train SESSION.mcap... -o SPACE.mcap [options]
#include <cstdio>
#include <string>

#include "clients/cli/args.h"
#include "clients/cli/commands.h"
#include "clients/cli/register_session.h"
#include "clients/cli/train_job.h"

namespace articula::cli {

namespace {

constexpr const char* kHelp =
    "usage: articula train SESSION.mcap... [--reference SESSION:FRAME] -o SPACE.mcap [--registered REG.mcap...]\n"
    "                      [--pca-every 10] [--components 50] [--weights mouth|none|FILE] [--texture]\n"
    "                      [--pictures DIR] [--gltf SPACE.glb [--gltf-components 10]]\n\n"
    "Learns a viseme space from recorded sessions (audio and transcript inside): every 3D frame registered\n"
    "to one reference face, each transcript aligned and every frame labelled with its phone, then a\n"
    "mouth-weighted PCA of the registered shapes and one cluster per phone (docs/FORMATS.md, \"Viseme spaces\").\n\n"
    "  SESSION.mcap         recorded sessions of one rig and one face\n"
    "  --reference S:F      the reference face: 3D frame F of session S (default: the first session's frame 0)\n"
    "  -o SPACE.mcap        the viseme space (written whole or not at all)\n"
    "  --registered R.mcap  reuse what `articula register` wrote for these sessions (repeatable)\n"
    "  --pca-every N        the PCA sees every Nth labelled frame (default 10); all are projected\n"
    "  --components K       components kept (default 50)\n"
    "  --weights W          mouth (default: the mouth region from the reference's markers, a small floor\n"
    "                       elsewhere), none (plain PCA) or a file with one weight per reference vertex\n"
    "  --texture            a texture PCA beside the shape's\n"
    "  --pictures DIR       the paper's figures and more: reference, components at +-3 sd, per-phone mean and\n"
    "                       core faces, explained variance, the weight map, frames over components 1-2\n"
    "  --gltf SPACE.glb     the mean face with the first components as morph targets (Blender, three.js)\n"
    "  --gltf-components N  morph targets in the .glb (default 10), each one standard deviation\n"
    "  --visemes TABLE      the viseme table naming each phone's class (default phones)\n"
    "  --vertex-step N      registration: a reference vertex every N cells of 0.5 mm (default 2)\n"
    "  --quiet              no progress lines\n";

int Fail(const std::string& message) {
  std::fprintf(stderr, "articula train: error: %s\n", message.c_str());
  return 2;
}

}  // namespace

int TrainCommand(int argc, char** argv) {
  auto args = ParseArgs(argc, argv, 1,
                        {"--reference", "-o", "--registered", "--pca-every", "--components", "--weights", "--visemes",
                         "--vertex-step", "--pictures", "--gltf", "--gltf-components"},
                        {"--help", "-h", "--quiet", "--texture"}, {"--registered"});
  if (!args) return Fail(args.message() + " (see articula train --help)");
  if (args->Has("--help") || args->Has("-h")) {
    std::fputs(kHelp, stdout);
    return 0;
  }
  TrainJob job;
  job.sessions = args->positional;
  if (job.sessions.empty()) return Fail("no sessions given (see articula train --help)");
  if (!args->Has("-o")) return Fail("missing -o SPACE.mcap");
  job.output = args->Get("-o");
  job.registered = args->All("--registered");
  job.quiet = args->Has("--quiet");
  job.options.texture = args->Has("--texture");
  job.options.weights = args->Get("--weights", "mouth");
  job.visemes = args->Get("--visemes", "phones");
  job.pictures_dir = args->Get("--pictures");
  job.gltf = args->Get("--gltf");
  auto morphs = args->GetInt("--gltf-components", job.gltf_components);
  if (!morphs) return Fail(morphs.message());
  if (*morphs < 1) return Fail("--gltf-components must be >= 1");
  job.gltf_components = *morphs;
  if (args->Has("--reference")) {
    RegisterJob ref;
    if (Status s = ParseReference(args->Get("--reference"), &ref); !s) return Fail(s.message());
    job.reference_session = ref.reference_session;
    job.reference_frame = ref.reference_frame;
  }
  auto every = args->GetInt("--pca-every", job.options.pca_every);
  if (!every) return Fail(every.message());
  job.options.pca_every = *every;
  auto components = args->GetInt("--components", job.options.pca.components);
  if (!components) return Fail(components.message());
  job.options.pca.components = *components;
  auto step = args->GetInt("--vertex-step", job.registration.vertex_step);
  if (!step) return Fail(step.message());
  job.registration.vertex_step = *step;

  auto s = RunTrain(job);
  if (!s) return Fail(s.message());
  for (const SessionTrained& st : s->sessions) {
    std::printf("%s: %llu 3D frames, %llu registered, %llu inside aligned speech%s\n", st.session.c_str(),
                static_cast<unsigned long long>(st.frames), static_cast<unsigned long long>(st.registered),
                static_cast<unsigned long long>(st.in_speech), st.has_transcript ? "" : " (no transcript: left out)");
    for (const std::string& w : st.warnings) std::printf("  warning: %s\n", w.c_str());
  }
  const auto& c = s->counts;
  std::printf("frames: %llu in %zu sessions; used %llu (PCA on %llu); left out: %llu without transcript, %llu not "
              "registered, %llu outside aligned speech, %llu incomplete in the crop\n",
              static_cast<unsigned long long>(s->frames), s->sessions.size(), static_cast<unsigned long long>(c.used),
              static_cast<unsigned long long>(c.pca_samples), static_cast<unsigned long long>(s->without_transcript),
              static_cast<unsigned long long>(s->registration_failed), static_cast<unsigned long long>(c.outside_speech),
              static_cast<unsigned long long>(c.incomplete));
  std::printf("space: %zu shape vertices, %d components explaining %.1f%% of the weighted variance, %zu phone "
              "clusters\n",
              s->shape_vertices, s->components, 100 * s->explained, s->clusters);
  std::printf("time: align %.1f s, register %.1f s, train %.1f s (sample %.1f, PCA %.1f, project %.1f, cluster %.2f), "
              "write %.1f s, total %.1f s; wrote %s\n",
              s->align_s, s->register_s, s->train_s, c.sample_ms / 1000, c.pca_ms / 1000, c.project_ms / 1000,
              c.cluster_ms / 1000, s->write_s, s->wall_s, job.output.c_str());
  return 0;
}

}  // namespace articula::cli
