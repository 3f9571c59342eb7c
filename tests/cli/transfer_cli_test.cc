// `articula transfer` end to end: a space trained on a short virtual-rig
// session moved onto another person's neutral face exported by `articula
// simulate --export-neutral` (metres, y up, facing +z), then animated; and
// the bad inputs it must refuse, each one error, exit 2, nothing written.
#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "pipeline/io/gltf_morph.h"
#include "pipeline/io/ply.h"
#include "pipeline/io/wav_io.h"
#include "pipeline/model/viseme_space_file.h"
#include "pipeline/speech/festival.h"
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
