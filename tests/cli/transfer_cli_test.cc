// `articula transfer` end to end: a space trained on a short virtual-rig
// session moved onto another person's neutral face exported by `articula
// simulate --export-neutral` (metres, y up, facing +z), then animated; and
// the bad inputs it must refuse, each one error, exit 2, nothing written.
#include <cmath>
#include <filesystem>
#include <functional>
#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "pipeline/io/gltf_morph.h"
#include "pipeline/io/ply.h"
#include "pipeline/io/wav_io.h"
#include "pipeline/model/viseme_space_file.h"
#include "pipeline/sim/head_model.h"
#include "pipeline/sim/neutral_mesh.h"
#include "pipeline/speech/festival.h"
#include "pipeline/transfer/articulation_transfer.h"
#include "pipeline/transfer/landmarks.h"
#include "tests/support/cli_runner.h"
#include "tests/support/test_data.h"

namespace articula {
namespace {

namespace fs = std::filesystem;
using ::articula::testing::RunCli;

class TransferCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::TempDir("transfer_cli_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    const auto sim = RunCli("simulate --text \"The birch canoe slid on the smooth planks.\" --seed 2 -o " +
                                (dir_ / "s.mcap").string(),
                            dir_);
    ASSERT_EQ(sim.code, 0) << sim.err;
    const auto train = RunCli("train " + (dir_ / "s.mcap").string() + " --components 10 --pca-every 4 --quiet -o " +
                                  (dir_ / "space.mcap").string(),
                              dir_);
    ASSERT_EQ(train.code, 0) << train.err;
    const auto b = RunCli("simulate --export-neutral " + (dir_ / "b.ply").string() +
                              " --identity face_width=1.1,face_length=0.92,nose=1.25,lip_thickness=1.3,jaw_width=1.15",
                          dir_);
    ASSERT_EQ(b.code, 0) << b.err;
  }
  fs::path dir_;
};

TEST_F(TransferCli, MovesTheSpaceOntoAnotherFaceThatThenAnimates) {
  const auto r = RunCli("transfer --space " + (dir_ / "space.mcap").string() + " --target " + (dir_ / "b.ply").string() +
                            " -o " + (dir_ / "b_space.mcap").string() + " --gltf " + (dir_ / "b.glb").string() +
                            " --pictures " + (dir_ / "pics").string(),
                        dir_);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("metres, up +y, facing +z"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("pictures in"), std::string::npos) << r.out;
  for (const char* name : {"visemes.png", "correspondence.png"}) {
    const cv::Mat picture = cv::imread((dir_ / "pics" / name).string());
    EXPECT_FALSE(picture.empty()) << name;
    EXPECT_GE(picture.cols, 600) << name;  // several faces side by side
  }
  auto mesh = io::ReadPly((dir_ / "b.ply").string());
  ASSERT_TRUE(mesh);
  auto space = model::ReadVisemeSpace((dir_ / "b_space.mcap").string());
  ASSERT_TRUE(space) << space.message();
  // On the target's own vertices (and the lip cut's copies after them), in
  // head coordinates (mm, y down), with the target's triangles.
  EXPECT_GT(space->vertices.size(), mesh->vertices_mm.size());
  EXPECT_LT(space->vertices.size(), mesh->vertices_mm.size() + 200);
  EXPECT_EQ(space->faces.size(), 3 * mesh->faces.size());
  EXPECT_EQ(space->provenance.at("transfer"), "onto " + (dir_ / "b.ply").string());
  EXPECT_NEAR(space->shape.mean[1], -1000 * mesh->vertices_mm[0].y(), 20);  // within the articulation's reach
  EXPECT_TRUE(fs::is_regular_file(dir_ / "b.glb"));
  // The target's own texture kept, the copies taking their originals'.
  const std::string& grey = space->reference.grey();
  ASSERT_EQ(grey.size(), space->vertices.size());
  for (size_t i = 0; i < mesh->grey.size(); ++i) ASSERT_EQ(static_cast<uint8_t>(grey[i]), mesh->grey[i]) << i;
  auto u = speech::Synthesize("Help the woman.");
  ASSERT_TRUE(u) << u.message();
  ASSERT_TRUE(io::WriteWav(u->audio, (dir_ / "help.wav").string()));
  const auto a = RunCli("animate --space " + (dir_ / "b_space.mcap").string() + " " + (dir_ / "help.wav").string() +
                            " --text \"Help the woman.\" -o " + (dir_ / "help.glb").string(),
                        dir_);
  ASSERT_EQ(a.code, 0) << a.err;
  EXPECT_NE(a.out.find("lips closed on 2 of 2 /p b m/"), std::string::npos) << a.out;  // "help", "woman"
}

// The same face as OBJ (1-based corners, with normals' slashes).
TEST_F(TransferCli, ReadsTheTargetAsObjToo) {
  auto mesh = io::ReadPly((dir_ / "b.ply").string());
  ASSERT_TRUE(mesh);
  {
    std::ofstream obj(dir_ / "b.obj");
    obj << "# person B\n";
    for (const Eigen::Vector3f& v : mesh->vertices_mm) obj << "v " << v.x() << " " << v.y() << " " << v.z() << "\n";
    for (const Eigen::Vector3i& f : mesh->faces) obj << "f " << f[0] + 1 << "//1 " << f[1] + 1 << "//1 " << f[2] + 1 << "//1\n";
  }
  const auto r = RunCli("transfer --space " + (dir_ / "space.mcap").string() + " --target " + (dir_ / "b.obj").string() +
                            " -o " + (dir_ / "b_obj.mcap").string(),
                        dir_);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("metres, up +y, facing +z"), std::string::npos) << r.out;
  auto space = model::ReadVisemeSpace((dir_ / "b_obj.mcap").string());
  ASSERT_TRUE(space) << space.message();
  EXPECT_EQ(space->faces.size(), 3 * mesh->faces.size());
}

// What is not the face is left alone: a target with eyeballs in its eye
// openings, teeth behind its lips and the back of a head (each its own
// surface, as face models have them) keeps them still, while its lips move.
TEST_F(TransferCli, LeavesEyesTeethAndTheBackOfTheHeadAlone) {
  const sim::HeadModel head(sim::Identity::PersonB());
  auto face = sim::MakeNeutralMesh(head);
  ASSERT_TRUE(face) << face.message();
  Mesh target = face->mesh;  // head coordinates (mm, y down, z away)
  const size_t n_face = target.vertices_mm.size();
  // Eye centres: the middle of each eye's material on the head model.
  Eigen::Vector3f eye_sum[2] = {Eigen::Vector3f::Zero(), Eigen::Vector3f::Zero()};
  int eye_count[2] = {0, 0};
  for (double y = -60; y <= 60; y += 1)
    for (double x = -70; x <= 70; x += 1) {
      const sim::SurfacePoint p = head.At(x, y, sim::HeadPose());
      if (p.hit && (p.material == sim::Material::kEye || p.material == sim::Material::kIris)) {
        eye_sum[x > 0] += Eigen::Vector3f(static_cast<float>(x), static_cast<float>(y), static_cast<float>(p.z_mm));
        ++eye_count[x > 0];
      }
    }
  ASSERT_GT(eye_count[0], 20);
  ASSERT_GT(eye_count[1], 20);
  std::vector<std::pair<size_t, size_t>> parts;  // [begin, end) of each added surface
  const auto add_grid = [&](const std::function<Eigen::Vector3f(double, double)>& at, int rows, int cols) {
    const size_t base = target.vertices_mm.size();
    for (int r = 0; r < rows; ++r)
      for (int c = 0; c < cols; ++c) target.vertices_mm.push_back(at(r / (rows - 1.0), c / (cols - 1.0)));
    for (int r = 0; r + 1 < rows; ++r)
      for (int c = 0; c + 1 < cols; ++c) {
        const int a = static_cast<int>(base) + r * cols + c;
        target.faces.emplace_back(a, a + cols, a + 1);
        target.faces.emplace_back(a + 1, a + cols, a + cols + 1);
      }
    parts.emplace_back(base, target.vertices_mm.size());
  };
  for (int e = 0; e < 2; ++e) {  // an eyeball of 12 mm radius, its front 3 mm behind the opening
    const Eigen::Vector3f c = eye_sum[e] / static_cast<float>(eye_count[e]) + Eigen::Vector3f(0, 0, 15);
    add_grid([&](double u, double v) {
      const double t = (u - 0.5) * M_PI * 0.8, p = (v - 0.5) * M_PI * 0.8;
      return Eigen::Vector3f(c.x() + static_cast<float>(12 * std::cos(t) * std::sin(p)), c.y() + static_cast<float>(12 * std::sin(t)),
                             c.z() - static_cast<float>(12 * std::cos(t) * std::cos(p)));
    }, 20, 20);
  }
  const float lips_z = static_cast<float>(head.NeutralDepthAt(0, head.mouth_y()));
  add_grid([&](double u, double v) {  // teeth: a curved slab 10 mm behind the lips
    const double x = (v - 0.5) * 40;
    return Eigen::Vector3f(static_cast<float>(x), static_cast<float>(head.mouth_y() + (u - 0.5) * 16),
                           lips_z + 10 + static_cast<float>(0.02 * x * x));
  }, 12, 30);
  add_grid([&](double u, double v) {  // the back of the head, 100-180 mm behind the face
    const double t = (u - 0.5) * M_PI * 0.9, p = (v - 0.5) * M_PI * 0.9;
    return Eigen::Vector3f(static_cast<float>(80 * std::cos(t) * std::sin(p)), static_cast<float>(100 * std::sin(t)),
                           static_cast<float>(180 - 80 * std::cos(t) * std::cos(p)));
  }, 40, 40);
  target.grey.resize(target.vertices_mm.size(), 150);
  auto space = model::ReadVisemeSpace((dir_ / "space.mcap").string());
  ASSERT_TRUE(space) << space.message();
  transfer::TransferOptions options;
  options.frame.units = "mm";  // the head frame: y down, facing -z
  options.frame.up = "-y";
  options.frame.facing = "-z";
  auto result = transfer::TransferSpace(*space, target, "B with eyes, teeth and a head", options);
  ASSERT_TRUE(result) << result.message();
  // The widest-open phone's core against rest: the lips move centimetres,
  // each added surface not at all (a tenth of a millimetre: the fill's
  // floating point).
  const model::PhoneCluster* open = &space->clusters[0];
  for (const model::PhoneCluster& c : space->clusters)
    if (c.core_aperture_mean_mm > open->core_aperture_mean_mm) open = &c;
  const std::vector<Eigen::Vector3f> rest = model::FaceAt(result->space, result->neutral);
  const std::vector<Eigen::Vector3f> wide = model::FaceAt(result->space, open->core_mean.cast<float>());
  float lips = 0;
  for (size_t i = 0; i < n_face; ++i)
    if (std::abs(face->material[i][1] - head.mouth_y()) < 8 && std::abs(face->material[i][0]) < 15)
      lips = std::max(lips, (wide[i] - rest[i]).norm());
  EXPECT_GT(lips, 5) << open->phone;
  const char* names[] = {"the right eyeball", "the left eyeball", "the teeth", "the back of the head"};
  for (size_t p = 0; p < parts.size(); ++p) {
    float moved = 0;
    for (size_t i = parts[p].first; i < parts[p].second; ++i) moved = std::max(moved, (wide[i] - rest[i]).norm());
    EXPECT_LT(moved, 0.1) << names[p];
  }
}

// The same face as glTF binary (written by the trainer's own glTF writer,
// which stores metres, y up) and as ASCII PLY with its texture: both read,
// the texture placing the lip line as the binary PLY's does.
TEST_F(TransferCli, ReadsTheTargetAsGlbAndAsciiPly) {
  auto mesh = io::ReadPly((dir_ / "b.ply").string());
  ASSERT_TRUE(mesh);
  io::MorphMesh glb;
  for (const Eigen::Vector3f& v : mesh->vertices_mm) glb.vertices.emplace_back(1000 * v.x(), -1000 * v.y(), -1000 * v.z());
  for (const Eigen::Vector3i& f : mesh->faces)
    for (int c = 0; c < 3; ++c) glb.faces.push_back(static_cast<uint32_t>(f[c]));
  glb.grey = mesh->grey;
  glb.name = "B";
  ASSERT_TRUE(io::WriteMorphGlb(glb, (dir_ / "b.glb").string()));
  {
    std::ofstream ply(dir_ / "b_ascii.ply");
    ply << "ply\nformat ascii 1.0\ncomment person B\nelement vertex " << mesh->vertices_mm.size()
        << "\nproperty double x\nproperty double y\nproperty double z\nproperty uchar red\nproperty uchar green\n"
           "property uchar blue\nelement face "
        << mesh->faces.size() << "\nproperty list uchar int vertex_indices\nend_header\n";
    ply.precision(9);
    for (size_t i = 0; i < mesh->vertices_mm.size(); ++i) {
      const Eigen::Vector3f& v = mesh->vertices_mm[i];
      const int g = mesh->grey[i];
      ply << v.x() << " " << v.y() << " " << v.z() << " " << g << " " << g << " " << g << "\n";
    }
    for (const Eigen::Vector3i& f : mesh->faces) ply << "3 " << f[0] << " " << f[1] << " " << f[2] << "\n";
  }
  for (const char* name : {"b.glb", "b_ascii.ply"}) {
    const auto r = RunCli("transfer --space " + (dir_ / "space.mcap").string() + " --target " + (dir_ / name).string() +
                              " -o " + (dir_ / "t.mcap").string(),
                          dir_);
    ASSERT_EQ(r.code, 0) << name << "\n" << r.err;
    EXPECT_NE(r.out.find("metres, up +y, facing +z"), std::string::npos) << r.out;
    EXPECT_EQ(r.out.find("lip line placed by the texture in 0 of"), std::string::npos) << r.out;
    auto space = model::ReadVisemeSpace((dir_ / "t.mcap").string());
    ASSERT_TRUE(space) << space.message();
    EXPECT_EQ(space->faces.size(), 3 * mesh->faces.size()) << name;
    fs::remove(dir_ / "t.mcap");
  }
}

// The landmarks found are written beside the pictures in the form
// --landmarks reads; given back they are used; moved off the face or away
// from the lips they are refused, naming the landmark.
TEST_F(TransferCli, TakesLandmarksAndRefusesOnesThatContradictTheFace) {
  const std::string common = "transfer --space " + (dir_ / "space.mcap").string() + " --target " + (dir_ / "b.ply").string();
  const auto found = RunCli(common + " -o " + (dir_ / "found.mcap").string() + " --pictures " + (dir_ / "pics").string(), dir_);
  ASSERT_EQ(found.code, 0) << found.err;
  EXPECT_NE(found.out.find("landmarks (found): nose tip ("), std::string::npos) << found.out;
  auto landmarks = transfer::ReadLandmarks((dir_ / "pics" / "landmarks.json").string());
  ASSERT_TRUE(landmarks) << landmarks.message();
  ASSERT_TRUE(landmarks->nose_tip);
  ASSERT_EQ(landmarks->mouth_corners.size(), 2u);
  // In metres, y up (as B is stored): the corners either side of the
  // midline, 20-40 mm below the tip (B's mouth is 55 mm wide).
  for (const Eigen::Vector3f& c : landmarks->mouth_corners) {
    EXPECT_NEAR(std::abs(c.x()), 0.0275, 0.004);
    EXPECT_GT(landmarks->nose_tip->y() - c.y(), 0.02);
    EXPECT_LT(landmarks->nose_tip->y() - c.y(), 0.04);
  }
  const auto given = RunCli(common + " -o " + (dir_ / "given.mcap").string() + " --landmarks " +
                                (dir_ / "pics" / "landmarks.json").string(),
                            dir_);
  ASSERT_EQ(given.code, 0) << given.err;
  EXPECT_NE(given.out.find("landmarks (given"), std::string::npos) << given.out;

  auto mesh = io::ReadPly((dir_ / "b.ply").string());
  ASSERT_TRUE(mesh);
  const auto vertex_near = [&](float x, float y) {  // B's front vertex nearest (x, y), metres
    Eigen::Vector3f best(1, 1, 1);
    for (const Eigen::Vector3f& v : mesh->vertices_mm)
      if (v.z() > landmarks->nose_tip->z() - 0.05f && std::hypot(v.x() - x, v.y() - y) < std::hypot(best.x() - x, best.y() - y))
        best = v;
    return best;
  };
  const auto refused = [&](const transfer::FaceLandmarks& l, const std::string& needle) {
    std::ofstream(dir_ / "bad.json") << transfer::LandmarksJson(l);
    const auto r = RunCli(common + " -o " + (dir_ / "x.mcap").string() + " --landmarks " + (dir_ / "bad.json").string(), dir_);
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir_ / "x.mcap"));
  };
  transfer::FaceLandmarks off = *landmarks;
  off.nose_tip->z() += 0.03f;  // 30 mm in front of the nose
  refused(off, "landmark nose_tip is 3");
  transfer::FaceLandmarks low = *landmarks;
  const Eigen::Vector3f& c = low.mouth_corners[1];
  low.mouth_corners[1] = vertex_near(c.x() - 0.004f, c.y() - 0.015f);  // on the chin's side, 15 mm below the corner
  refused(low, "below the lip line found on the mesh");
  std::ofstream(dir_ / "text.json") << "nose tip at the front";
  const auto r = RunCli(common + " -o " + (dir_ / "x.mcap").string() + " --landmarks " + (dir_ / "text.json").string(), dir_);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("text.json: not JSON"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "x.mcap"));
}

TEST_F(TransferCli, BadInputIsOneErrorAndNothingIsWritten) {
  const std::string space = (dir_ / "space.mcap").string();
  const std::string outputs = " -o " + (dir_ / "x.mcap").string() + " --gltf " + (dir_ / "x.glb").string();
  std::ofstream(dir_ / "text.ply") << "not a mesh\n";
  std::ofstream(dir_ / "face.obj") << "v 0 0 0\nv 1 0 0\nf 1 2 3\n";
  std::ofstream(dir_ / "face.glb") << "glTF";
  // A flat sheet of triangles: no nose.
  Mesh flat;
  for (int r = 0; r < 60; ++r)
    for (int c = 0; c < 60; ++c) flat.vertices_mm.emplace_back(c * 0.003f - 0.09f, r * 0.003f - 0.09f, 0);
  for (int r = 0; r + 1 < 60; ++r)
    for (int c = 0; c + 1 < 60; ++c) flat.faces.emplace_back(r * 60 + c, (r + 1) * 60 + c, r * 60 + c + 1);
  ASSERT_TRUE(io::WritePly(flat, (dir_ / "flat.ply").string()));
  // A face-sized dome, told which way it faces: no face on it.
  Mesh dome;
  for (int r = 0; r < 80; ++r)
    for (int c = 0; c < 80; ++c) {
      const double t = (r / 79.0 - 0.5) * 2.8, p = (c / 79.0 - 0.5) * 2.8;
      dome.vertices_mm.emplace_back(0.09 * std::cos(t) * std::sin(p), 0.12 * std::sin(t), 0.09 * std::cos(t) * std::cos(p));
    }
  for (int r = 0; r + 1 < 80; ++r)
    for (int c = 0; c + 1 < 80; ++c) {
      dome.faces.emplace_back(r * 80 + c, (r + 1) * 80 + c, r * 80 + c + 1);
      dome.faces.emplace_back(r * 80 + c + 1, (r + 1) * 80 + c, (r + 1) * 80 + c + 1);
    }
  ASSERT_TRUE(io::WritePly(dome, (dir_ / "dome.ply").string()));
  const auto expect_error = [&](const std::string& args, const std::string& needle) {
    const auto r = RunCli("transfer " + args, dir_);
    EXPECT_EQ(r.code, 2) << args << "\n" << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << args << "\n" << r.err;
    EXPECT_FALSE(fs::exists(dir_ / "x.mcap")) << args;
    EXPECT_FALSE(fs::exists(dir_ / "x.glb")) << args;
  };
  expect_error("--space " + space + " --target " + (dir_ / "text.ply").string() + outputs, "text.ply");
  expect_error("--space " + space + " --target " + (dir_ / "face.obj").string() + outputs, "face.obj:3: face corner 3");
  expect_error("--space " + space + " --target " + (dir_ / "face.glb").string() + outputs, "face.glb");
  expect_error("--space " + space + " --target " + (dir_ / "face.stl").string() + outputs, "expected a .ply, .obj or .glb mesh");
  expect_error("--space " + space + " --target " + (dir_ / "flat.ply").string() + outputs, "pass --facing");
  expect_error("--space " + space + " --target " + (dir_ / "dome.ply").string() + " --facing +z --up +y" + outputs,
               "no face-like shape");
  expect_error("--space " + (dir_ / "b.ply").string() + " --target " + (dir_ / "b.ply").string() + outputs, "--space");
  expect_error("--space " + space + " --target " + (dir_ / "b.ply").string() + " --units inches" + outputs, "units");
  expect_error("--space " + space + " --target " + (dir_ / "b.ply").string() + " -o " + (dir_ / "x.txt").string(),
               "expected a .mcap path");
}

}  // namespace
}  // namespace articula
