// `articula reconstruct` as a user runs it: the real binary, real files.
// Bad input gives exit code 2, one error line naming the problem, and no
// output file.
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <sstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "pipeline/codec/codec_factory.h"
#include "pipeline/io/calibration_io.h"
#include "pipeline/io/pcd.h"
#include "pipeline/sim/analytic_scene.h"
#include "pipeline/sim/default_rig.h"
#include "pipeline/sim/pattern_renderer.h"
#include "tests/support/cli_runner.h"
#include "tests/support/test_data.h"

namespace articula {
namespace {

namespace fs = std::filesystem;

using ::articula::testing::CliRun;
CliRun Cli(const std::string& args, const fs::path& dir) { return ::articula::testing::RunCli(args, dir); }
int Lines(const std::string& s) { return ::articula::testing::CountLines(s); }

class ReconstructCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = ::articula::testing::TempDir(::testing::UnitTest::GetInstance()->current_test_info()->name());
    const Calibration c = sim::DefaultRigCalibration();
    ASSERT_TRUE(io::WriteCalibration(c, (dir_ / "rig.xml").string()));
    codec::CodecOptions o;
    o.projector_size = c.projector_size;
    auto codec = codec::CreateCodec(o);
    ASSERT_TRUE(codec);
    const auto group = sim::RenderPatterns(sim::SphereScene(), c, (*codec)->GeneratePatterns(), sim::RenderOptions());
    for (size_t i = 0; i < group.frames.size(); ++i) {
      std::string name = "f";
      name.append(std::to_string(i)).append(".png");  // not "f" + ...: GCC 12 false -Wrestrict
      const fs::path p = dir_ / name;
      ASSERT_TRUE(cv::imwrite(p.string(), group.frames[i]));
      images_.append(" ").append(p.string());
    }
    out_ = dir_ / "out";
    fs::create_directories(out_);
  }

  // Expects a clean failure: code 2, one line on stderr containing `what`, no output.
  void ExpectBadInput(const std::string& args, const std::string& what) {
    const CliRun r = Cli(args, dir_);
    EXPECT_EQ(r.code, 2) << args << "\n" << r.err;
    EXPECT_EQ(Lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(what), std::string::npos) << r.err;
    EXPECT_TRUE(fs::is_empty(out_)) << "partial output left for: " << args;
  }

  std::string Outputs() const {
    return " -o " + (out_ / "s.pcd").string() + " -o " + (out_ / "s.ply").string() + " -o " + (out_ / "s.png").string();
  }
  std::string Calib() const { return " --calibration " + (dir_ / "rig.xml").string(); }

  fs::path dir_, out_;
  std::string images_;
};

TEST_F(ReconstructCli, WritesAllOutputsAndOneSummaryLine) {
  const CliRun r = Cli("reconstruct" + Calib() + " --codec ps3+2" + Outputs() + images_, dir_);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(Lines(r.out), 1) << r.out;
  EXPECT_NE(r.out.find("valid points"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(" ms"), std::string::npos) << r.out;
  auto cloud = io::ReadPcd((out_ / "s.pcd").string());
  ASSERT_TRUE(cloud) << cloud.message();
  EXPECT_EQ(cloud->points_mm.size(), cv::Size(640, 480));
  EXPECT_GT(fs::file_size(out_ / "s.ply"), 1000000u);
  EXPECT_TRUE(!cv::imread((out_ / "s.png").string()).empty());
}

TEST_F(ReconstructCli, MissingImage) {
  ExpectBadInput("reconstruct" + Calib() + " --codec ps3+2" + Outputs() + " " + (dir_ / "f0.png").string() + " " +
                     (dir_ / "f1.png").string() + " " + (dir_ / "f2.png").string() + " " + (dir_ / "f3.png").string() +
                     " " + (dir_ / "gone.png").string(),
                 "gone.png: image file not found");
}

TEST_F(ReconstructCli, UnreadableImage) {
  std::ofstream(dir_ / "text.png") << "this is not a picture";
  ExpectBadInput("reconstruct" + Calib() + " --codec ps3+2" + Outputs() + " " + (dir_ / "f0.png").string() + " " +
                     (dir_ / "f1.png").string() + " " + (dir_ / "f2.png").string() + " " + (dir_ / "f3.png").string() +
                     " " + (dir_ / "text.png").string(),
                 "text.png: not a readable image");
}

TEST_F(ReconstructCli, WrongNumberOfImages) {
  ExpectBadInput("reconstruct" + Calib() + " --codec ps2x3" + Outputs() + images_, "codec ps2x3 needs 6 images, got 5");
}

TEST_F(ReconstructCli, ImageSizeDoesNotMatchCalibration) {
  cv::imwrite((dir_ / "small.png").string(), cv::Mat1b(240, 320, uint8_t{9}));
  ExpectBadInput("reconstruct" + Calib() + " --codec ps3" + Outputs() + " " + (dir_ / "f0.png").string() + " " +
                     (dir_ / "f1.png").string() + " " + (dir_ / "small.png").string(),
                 "small.png: image is 320x240, the calibration's camera is 640x480");
}

TEST_F(ReconstructCli, BrokenCalibration) {
  std::ofstream(dir_ / "broken.xml") << "<?xml version=\"1.0\"?>\n<opencv_storage>\n<Kc>oops";
  ExpectBadInput("reconstruct --calibration " + (dir_ / "broken.xml").string() + " --codec ps3+2" + Outputs() + images_,
                 "broken.xml");
  ExpectBadInput("reconstruct --calibration " + (dir_ / "absent.xml").string() + " --codec ps3+2" + Outputs() + images_,
                 "absent.xml: calibration file not found");
  // What crashed OpenCV's parser (a hostile tester's finds): the rig's own
  // calibration cut in half inside a tag, and 50,000 nested brackets.
  {
    std::ifstream in(dir_ / "rig.xml");
    std::string rig((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const size_t rp = rig.find("<Rp type_id=");
    ASSERT_NE(rp, std::string::npos);
    std::ofstream(dir_ / "cut.xml") << rig.substr(0, rp + 12);
  }
  ExpectBadInput("reconstruct --calibration " + (dir_ / "cut.xml").string() + " --codec ps3+2" + Outputs() + images_,
                 "the tag <Rp> is not closed (the file is cut off?)");
  std::ofstream(dir_ / "deep.yml") << "%YAML:1.0\nKc: " << std::string(50000, '[');
  ExpectBadInput("reconstruct --calibration " + (dir_ / "deep.yml").string() + " --codec ps3+2" + Outputs() + images_,
                 "deep.yml:2: nested deeper than 32 levels");
}

TEST_F(ReconstructCli, UnknownCodecAndOutputType) {
  ExpectBadInput("reconstruct" + Calib() + " --codec phase9" + Outputs() + images_, "unknown codec 'phase9'");
  ExpectBadInput("reconstruct" + Calib() + " --codec ps3+2 -o " + (out_ / "s.obj").string() + images_,
                 "expected .pcd, .ply or .png");
  ExpectBadInput("reconstruct" + Calib() + " --codec ps3+2 --periods x" + Outputs() + images_, "--periods");
  ExpectBadInput("reconstruct" + Calib() + " --codec ps3+2" + images_, "no output file given");
}

TEST(Cli, UnknownCommandIsUsageError) {
  const auto dir = ::articula::testing::TempDir("cli_unknown");
  const CliRun r = Cli("frobnicate", dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("unknown command 'frobnicate'"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace articula
