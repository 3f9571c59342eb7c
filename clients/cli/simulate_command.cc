// articula simulate: a recorded session from the virtual rig. Festival speaks
// the text, the coarticulation model moves the face, the rig films it at
// 200 Hz through the chosen codec's patterns; the session (frames, triggers,
// audio, transcript, rig) goes to one MCAP file and, on request, the ground
// truth of every 3D frame to a directory beside it.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "clients/cli/args.h"
#include "clients/cli/commands.h"
#include "clients/cli/simulate_job.h"
#include "clients/cli/speech_script.h"
#include "pipeline/io/atomic_file.h"
#include "pipeline/io/npy.h"
#include "pipeline/io/ply.h"
#include "pipeline/sim/neutral_mesh.h"

namespace articula::cli {

namespace fs = std::filesystem;

namespace {

constexpr const char* kDefaultCorpus = "../shared/data/speech/harvard.txt";

constexpr const char* kHelp =
    "usage: articula simulate (--text \"...\" | --sentences FILE) [--seconds S] [--seed N] [--noise SCALE]\n"
    "                         [--codec NAME] [--static-groups] [--ground-truth DIR [--truth-every N]]\n"
    "                         -o SESSION.mcap\n"
    "       articula simulate --export-neutral FACE.ply [--identity SPEC]\n\n"
    "  --text \"...\"          what the face says (spoken by Festival)\n"
    "  --sentences FILE      one sentence per line, spoken in order with 0.4 s pauses\n"
    "                        (default: ../shared/data/speech/harvard.txt)\n"
    "  --seconds S           session length (default: all of --text; 10 s of a sentence file;\n"
    "                        0: all the sentences)\n"
    "  --seed N              camera noise, head sway and blinks (default 1); same seed, same bytes\n"
    "  --noise SCALE         camera noise relative to the default sensor (read 0.5 levels, shot 1/60\n"
    "                        level^2 per level); 0 renders noise-free frames (default 1)\n"
    "  --codec NAME          ps3+2 (default), ps2x3, ps3, gray\n"
    "  --static-groups       hold the head still during each pattern group (the motion-free control)\n"
    "  --ground-truth DIR    per 3D frame: true depth (.pcd), surface coordinates and labels (.npy);\n"
    "                        markers, articulation, head pose and phones (.csv); DIR/truth.json\n"
    "  --truth-every N       the per-pixel files of every Nth 3D frame only (default 1; each is 7.7 MB;\n"
    "                        the .csv tables keep every 3D frame)\n"
    "  -o SESSION.mcap       the session file\n\n"
    "  --export-neutral FACE.ply   the head's neutral face as a mesh of its own (jittered samples, Delaunay),\n"
    "                        in metres, y up, facing +z, and FACE.material.npy: each vertex's material\n"
    "                        point (mm, float64 N x 2), its truth when the head articulates\n"
    "  --identity SPEC       another person: scales of face_width, face_length, nose, lip_thickness,\n"
    "                        jaw_width in [0.7, 1.4], e.g. face_width=1.1,nose=1.2, or B (the transfer proof's\n"
    "                        second person; default: the rig's own)\n";

int Fail(const std::string& message) {
  std::fprintf(stderr, "articula simulate: error: %s\n", message.c_str());
  return 2;
}

int ExportNeutral(const Args& args) {
  const std::string out = args.Get("--export-neutral");
  if (fs::path(out).extension() != ".ply") return Fail("--export-neutral " + out + ": expected a .ply path");
  sim::Identity identity;
  if (args.Has("--identity")) {
    auto id = sim::Identity::Parse(args.Get("--identity"));
    if (!id) return Fail("--identity " + id.message());
    identity = *id;
  }
  const sim::HeadModel head(identity);
  auto face = sim::MakeNeutralMesh(head);
  if (!face) return Fail(face.message());
  Mesh mesh = face->mesh;
  for (Eigen::Vector3f& v : mesh.vertices_mm) v = sim::HeadToTemplate(v);
  cv::Mat material(static_cast<int>(face->material.size()), 2, CV_64F);
  for (size_t i = 0; i < face->material.size(); ++i) {
    material.at<double>(static_cast<int>(i), 0) = face->material[i][0];
    material.at<double>(static_cast<int>(i), 1) = face->material[i][1];
  }
  const std::string material_path = (fs::path(out).parent_path() / fs::path(out).stem()).string() + ".material.npy";
  io::AtomicFile ply(out), npy(material_path);
  if (Status st = io::WritePly(mesh, ply.temp_path()); !st) return Fail(st.message());
  if (Status st = io::WriteNpy(material, npy.temp_path()); !st) return Fail(st.message());
  if (Status st = ply.Commit(); !st) return Fail(st.message());
  if (Status st = npy.Commit(); !st) return Fail(st.message());
  std::printf("wrote %s: the neutral face of identity %s, %zu vertices, %zu triangles (metres, y up, facing +z); "
              "material points in %s\n",
              out.c_str(), identity.ToString().c_str(), mesh.vertices_mm.size(), mesh.faces.size(),
              material_path.c_str());
  return 0;
}

}  // namespace

int SimulateCommand(int argc, char** argv) {
  auto args = ParseArgs(argc, argv, 1,
                        {"--text", "--sentences", "--seconds", "--seed", "--noise", "--codec", "--ground-truth", "--truth-every", "-o",
                         "--export-neutral", "--identity"},
                        {"--help", "-h", "--static-groups"}, {});
  if (!args) return Fail(args.message() + " (see articula simulate --help)");
  if (args->Has("--help") || args->Has("-h")) {
    std::fputs(kHelp, stdout);
    return 0;
  }
  if (!args->positional.empty()) return Fail("unexpected argument '" + args->positional[0] + "'");
  if (args->Has("--export-neutral")) {
    if (args->Has("-o") || args->Has("--text") || args->Has("--sentences"))
      return Fail("--export-neutral writes the face alone: no -o, --text or --sentences");
    return ExportNeutral(*args);
  }
  if (args->Has("--identity"))
    return Fail("--identity is for --export-neutral (the rig films its own person)");
  if (!args->Has("-o")) return Fail("missing -o SESSION.mcap");
  if (args->Has("--text") && args->Has("--sentences")) return Fail("give --text or --sentences, not both");
  const std::string out = args->Get("-o");
  auto seconds = args->GetDouble("--seconds", args->Has("--text") ? 0.0 : 10.0);
  auto seed = args->GetInt("--seed", 1);
  auto noise = args->GetDouble("--noise", 1.0);
  auto truth_every = args->GetInt("--truth-every", 1);
  if (!truth_every) return Fail(truth_every.message());
  if (*truth_every < 1) return Fail("--truth-every must be >= 1");
  if (!seconds) return Fail(seconds.message());
  if (!seed) return Fail(seed.message());
  if (!noise) return Fail(noise.message());
  if (args->Has("--seconds") && !(*seconds >= 0 && *seconds <= 3600))
    return Fail("--seconds must be in [0, 3600] (0: all the sentences)");
  if (*seed < 0) return Fail("--seed must be >= 0");
  if (!(*noise >= 0 && *noise <= 100)) return Fail("--noise must be in [0, 100]");

  std::vector<std::string> sentences;
  if (args->Has("--text")) {
    sentences = {args->Get("--text")};
  } else {
    const std::string file = args->Get("--sentences", kDefaultCorpus);
    if (!args->Has("--sentences") && !fs::exists(file))
      return Fail(std::string("no --text or --sentences given and the default corpus ") + kDefaultCorpus +
                  " is not there (run from the repository beside ../shared, or pass one)");
    auto read = ReadSentences(file);
    if (!read) return Fail(read.message());
    sentences = std::move(*read);
  }

  SimulateJob job;
  job.sentences = std::move(sentences);
  job.seconds = *seconds;
  job.seed = static_cast<uint64_t>(*seed);
  job.noise = *noise;
  job.codec = args->Get("--codec", "ps3+2");
  job.static_groups = args->Has("--static-groups");
  job.ground_truth_dir = args->Get("--ground-truth");
  job.truth_every = *truth_every;
  job.output = out;
  auto summary = RunSimulateJob(job);
  if (!summary) return Fail(summary.message());
  std::printf("wrote %s: %.2f s, %llu camera frames (%llu 3D frames of %s), %zu sentences, %.1f MB; "
              "rendered at %.1f frames/s\n",
              out.c_str(), summary->seconds, static_cast<unsigned long long>(summary->frames),
              static_cast<unsigned long long>(summary->groups), job.codec.c_str(), summary->sentences,
              fs::file_size(out) / 1e6, summary->frames_per_s);
  if (!job.ground_truth_dir.empty())
    std::printf("ground truth in %s (truth.json describes the files)\n", job.ground_truth_dir.c_str());
  return 0;
}

}  // namespace articula::cli
