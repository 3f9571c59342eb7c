// articula transfer: a viseme space moved onto another person's neutral face
// mesh (pipeline/transfer/articulation_transfer.h), so `articula animate`
// animates that face.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>

#include "clients/cli/args.h"
#include "clients/cli/commands.h"
#include "clients/cli/transfer_pictures.h"
#include "pipeline/io/atomic_file.h"
#include "pipeline/io/gltf_read.h"
#include "pipeline/io/obj.h"
#include "pipeline/io/ply.h"
#include "pipeline/model/space_gltf.h"
#include "pipeline/model/viseme_space_file.h"
#include "pipeline/transfer/articulation_transfer.h"

namespace articula::cli {

namespace fs = std::filesystem;

namespace {

constexpr const char* kHelp =
    "usage: articula transfer --space SPACE.mcap --target NEUTRAL.(ply|obj|glb) -o TARGET_SPACE.mcap [--gltf TARGET.glb]\n"
    "                         [--landmarks FILE.json] [--pictures DIR] [--units mm|m|auto] [--up +y|-y|auto]\n"
    "                         [--facing +z|-z|auto] [--quiet]\n\n"
    "Moves a viseme space's articulation onto another person's neutral face mesh (its own topology), so\n"
    "`articula animate --space TARGET_SPACE.mcap` animates that face (docs/VISEMES.md, \"Transfer\").\n\n"
    "  --space SPACE.mcap      a viseme space from `articula train`\n"
    "  --target NEUTRAL.ply    the neutral face (lips together, mouth closed): PLY (ascii or binary), OBJ or\n"
    "                          glTF binary (.glb)\n"
    "  -o TARGET_SPACE.mcap    the space on the target's vertices (same format; provenance says transfer)\n"
    "  --gltf TARGET.glb       the target with the space's first 10 components as morph targets\n"
    "  --landmarks FILE.json   {\"nose_tip\": [x,y,z], \"mouth_corners\": [[x,y,z],[x,y,z]], \"chin\": [x,y,z]}, any of\n"
    "                          them, in the target's own coordinates: the fit starts at the nose tip, the mouth is\n"
    "                          cut from corner to corner; found on the shape and texture when not given\n"
    "  --pictures DIR          visemes.png (the space's face and the target at the same visemes),\n"
    "                          correspondence.png (the space's texture carried onto the target) and\n"
    "                          landmarks.json (the landmarks used, in the form --landmarks reads)\n"
    "  --units, --up, --facing how the target is stored; found from its shape by default (metres or\n"
    "                          millimetres by its size, the facing by its nose, up by the nose's profile)\n"
    "  --quiet                 no progress lines\n";

int Fail(const std::string& message) {
  std::fprintf(stderr, "articula transfer: error: %s\n", message.c_str());
  return 2;
}

}  // namespace

int TransferCommand(int argc, char** argv) {
  using Clock = std::chrono::steady_clock;
  auto args = ParseArgs(argc, argv, 1, {"--space", "--target", "-o", "--gltf", "--units", "--up", "--facing", "--pictures", "--landmarks"},
                        {"--help", "-h", "--quiet"}, {});
  if (!args) return Fail(args.message() + " (see articula transfer --help)");
  if (args->Has("--help") || args->Has("-h")) {
    std::fputs(kHelp, stdout);
    return 0;
  }
  if (!args->positional.empty()) return Fail("unexpected argument '" + args->positional[0] + "'");
  if (!args->Has("--space")) return Fail("missing --space SPACE.mcap");
  if (!args->Has("--target")) return Fail("missing --target NEUTRAL.ply");
  if (!args->Has("-o")) return Fail("missing -o TARGET_SPACE.mcap");
  const std::string out = args->Get("-o"), gltf = args->Get("--gltf"), target_path = args->Get("--target");
  if (fs::path(out).extension() != ".mcap") return Fail("-o " + out + ": expected a .mcap path");
  if (!gltf.empty() && fs::path(gltf).extension() != ".glb") return Fail("--gltf " + gltf + ": expected a .glb path");
  for (const std::string& p : {out, gltf})
    if (!p.empty() && !fs::path(p).parent_path().empty() && !fs::is_directory(fs::path(p).parent_path()))
      return Fail(p + ": directory " + fs::path(p).parent_path().string() + " does not exist");
  const std::string extension = fs::path(target_path).extension().string();
  if (extension != ".ply" && extension != ".obj" && extension != ".glb")
    return Fail("--target " + target_path + ": expected a .ply, .obj or .glb mesh");
  transfer::TransferOptions options;
  options.frame.units = args->Get("--units", "auto");
  options.frame.up = args->Get("--up", "auto");
  options.frame.facing = args->Get("--facing", "auto");
  std::string error;
  if (!options.frame.IsValid(&error)) return Fail(error);
  if (args->Has("--landmarks")) {
    auto landmarks = transfer::ReadLandmarks(args->Get("--landmarks"));
    if (!landmarks) return Fail("--landmarks " + landmarks.message());
    options.landmarks = *landmarks;
  }
  const bool quiet = args->Has("--quiet");
  const auto say = [&](const std::string& line) {
    if (!quiet) std::fprintf(stderr, "[transfer] %s\n", line.c_str());
  };

  auto t0 = Clock::now();
  auto space = model::ReadVisemeSpace(args->Get("--space"));
  if (!space) return Fail("--space " + space.message());
  auto target = extension == ".obj"   ? io::ReadObj(target_path)
                : extension == ".glb" ? io::ReadGlb(target_path)
                                      : io::ReadPly(target_path);
  if (!target) return Fail("--target " + target.message());
  say(target_path + ": " + std::to_string(target->vertices_mm.size()) + " vertices, " +
      std::to_string(target->faces.size()) + " triangles");
  auto result = transfer::TransferSpace(*space, *target, target_path, options);
  if (!result) return Fail(result.message());
  const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();

  // Both outputs to temporaries first, renamed once both were written.
  io::AtomicFile space_file(out);
  if (Status s = model::WriteVisemeSpace(result->space, space_file.temp_path()); !s) return Fail(s.message());
  std::vector<io::AtomicFile> files;
  files.push_back(std::move(space_file));
  if (!gltf.empty()) {
    files.emplace_back(gltf);
    if (Status s = model::WriteSpaceGltf(result->space, files.back().temp_path(),
                                         std::min(10, result->space.components()));
        !s)
      return Fail(s.message());
  }
  std::vector<std::string> pictures;
  if (args->Has("--pictures")) {
    auto written = WriteTransferPictures(*space, *result, args->Get("--pictures"));
    if (!written) return Fail(written.message());
    pictures = *written;
    const std::string json = (fs::path(args->Get("--pictures")) / "landmarks.json").string();
    if (Status s = io::WriteFileAtomically(json, transfer::LandmarksJson(result->landmarks)); !s) return Fail(s.message());
    pictures.push_back("landmarks.json");
  }
  for (io::AtomicFile& f : files)
    if (Status s = f.Commit(); !s) return Fail(s.message());
  const transfer::TransferResult& r = *result;
  std::printf("%s: %s, up %s, facing %s; the space's face fitted with scale %.3f (rigid RMS %.2f mm, surface RMS "
              "%.2f mm, %.0f%% of it on the target); %d of %zu target vertices articulated from it (%d by mirror "
              "image), the rest filled; %zu copied to cut the lip line; %.1f s; wrote %s%s%s\n",
              target_path.c_str(), r.frame.units == "m" ? "metres" : "millimetres", r.frame.up.c_str(),
              r.frame.facing.c_str(), r.fit.similarity.scale, r.fit.rigid_rms_mm, r.fit.rms_mm, 100 * r.fit.plausible,
              r.articulated, target->vertices_mm.size(), r.mirrored, r.copied_from.size(), seconds, out.c_str(), gltf.empty() ? "" : " ",
              gltf.c_str());
  const size_t still = static_cast<size_t>(std::count(r.not_face.begin(), r.not_face.end(), true));
  if (still > 0) std::printf("%zu vertices on surfaces apart from the face (eyes, teeth, ...) kept still\n", still);
  const auto point = [&](const Eigen::Vector3f& p) {
    char buf[96];
    std::snprintf(buf, sizeof buf, r.frame.units == "m" ? "(%.4f, %.4f, %.4f)" : "(%.1f, %.1f, %.1f)", p.x(), p.y(), p.z());
    return std::string(buf);
  };
  std::printf("landmarks%s: nose tip %s", args->Has("--landmarks") ? " (given, and found where not)" : " (found)",
              r.landmarks.nose_tip ? point(*r.landmarks.nose_tip).c_str() : "none");
  if (r.landmarks.mouth_corners.size() == 2)
    std::printf(", mouth corners %s %s", point(r.landmarks.mouth_corners[0]).c_str(), point(r.landmarks.mouth_corners[1]).c_str());
  if (r.landmarks.chin) std::printf(", chin %s", point(*r.landmarks.chin).c_str());
  std::printf("; lip line placed by the texture in %d of %d columns\n", r.lip_line.from_texture,
              r.lip_line.empty() ? 0 : r.lip_line.last - r.lip_line.first + 1);
  if (!pictures.empty()) {
    std::printf("pictures in %s:", args->Get("--pictures").c_str());
    for (const std::string& p : pictures) std::printf(" %s", p.c_str());
    std::printf("\n");
  }
  return 0;
}

}  // namespace articula::cli
