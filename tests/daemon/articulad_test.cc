// articulad as a process: started with a config on the virtual rig, it
// publishes depth fields a subscriber receives in order; SIGTERM stops it
// cleanly (exit 0); a bad config or flag gives one error naming the field
// and exit 2; --check-config checks without running.
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <zmq.h>

#include "articula/stream.pb.h"
#include "clients/stream/depth_stream.h"
#include "tests/daemon/daemon_process.h"

namespace {

namespace fs = std::filesystem;
using TempDir = articula::testing::ScratchDir;
using articula::testing::Start;
using articula::testing::WaitExit;
using articula::testing::Read;
using articula::testing::RunDaemon;
using articula::testing::RunCli;

TEST(Articulad, PublishesDepthAndStopsCleanlyOnSigterm) {
  TempDir dir;
  const std::string endpoint = "ipc://" + (dir.path / "depth.sock").string();
  {
    std::ofstream config(dir.path / "articulad.yaml");
    config << "%YAML:1.0\nsource: \"sim\"\nsim_seconds: 0\npublish_endpoint: \"" << endpoint
           << "\"\npublish_hwm: 100\nstatus_interval_s: 1\n";
  }
  const pid_t pid = Start({"--config", (dir.path / "articulad.yaml").string()}, dir.path / "log.txt");
  ASSERT_GT(pid, 0);
  void* context = zmq_ctx_new();
  void* sub = zmq_socket(context, ZMQ_SUB);
  zmq_setsockopt(sub, ZMQ_SUBSCRIBE, "depth", 5);
  ASSERT_EQ(zmq_connect(sub, endpoint.c_str()), 0);
  int received = 0;
  uint64_t last_index = 0, last_sequence = 0;
  bool ordered = true;
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (received < 10 && std::chrono::steady_clock::now() < until) {
    const std::vector<std::string> parts = articula::stream::ReceiveMessage(sub, 200);
    if (parts.empty()) continue;
    articula::proto::DepthFieldHeader h;
    articula::DepthField depth;
    ASSERT_TRUE(articula::stream::DecodeDepthMessage(parts, &h, &depth));
    if (received > 0) ordered &= h.frame_index() > last_index && h.publish_sequence() == last_sequence + 1;
    last_index = h.frame_index();
    last_sequence = h.publish_sequence();
    EXPECT_GT(depth.CountValid(), 50000);  // the face, reconstructed
    ++received;
  }
  zmq_close(sub);
  zmq_ctx_term(context);
  ASSERT_EQ(kill(pid, SIGTERM), 0);
  const int code = WaitExit(pid, 15);
  if (code == -1) kill(pid, SIGKILL);
  const std::string log = Read(dir.path / "log.txt");
  EXPECT_EQ(received, 10) << log;
  EXPECT_TRUE(ordered);
  EXPECT_EQ(code, 0) << log;
  EXPECT_NE(log.find("articulad: publishing on " + endpoint), std::string::npos) << log;
  EXPECT_NE(log.find("signal 15: stopping"), std::string::npos) << log;
  EXPECT_NE(log.find("articulad: stopped:"), std::string::npos) << log;
}

TEST(Articulad, BadConfigsAndFlagsGiveOneErrorAndExitTwo) {
  TempDir dir;
  const fs::path log = dir.path / "log.txt";
  {
    std::ofstream(dir.path / "typo.yaml") << "%YAML:1.0\npublish_hwn: 3\n";
    std::ofstream(dir.path / "type.yaml") << "%YAML:1.0\nsim_seconds: \"ten\"\n";
    std::ofstream(dir.path / "junk.yaml") << "this is not yaml: [\n";
    std::ofstream(dir.path / "deep.yaml") << "%YAML:1.0\n" << std::string(50000, '[');  // crashed OpenCV's parser
  }
  EXPECT_EQ(RunDaemon({"--config", (dir.path / "deep.yaml").string(), "--check-config"}, log), 2);
  EXPECT_NE(Read(log).find("deep.yaml:2: nested deeper than 32 levels"), std::string::npos) << Read(log);
  EXPECT_EQ(RunDaemon({"--config", (dir.path / "typo.yaml").string()}, log), 2);
  EXPECT_NE(Read(log).find("unknown field 'publish_hwn'"), std::string::npos) << Read(log);
  EXPECT_EQ(RunDaemon({"--config", (dir.path / "type.yaml").string()}, log), 2);
  EXPECT_NE(Read(log).find("field 'sim_seconds': expected a number"), std::string::npos) << Read(log);
  EXPECT_EQ(RunDaemon({"--config", (dir.path / "junk.yaml").string()}, log), 2);
  EXPECT_NE(Read(log).find("junk.yaml"), std::string::npos) << Read(log);
  EXPECT_EQ(RunDaemon({"--config", (dir.path / "missing.yaml").string()}, log), 2);
  EXPECT_NE(Read(log).find("no such config file"), std::string::npos) << Read(log);
  EXPECT_EQ(RunDaemon({"--hwm", "0"}, log), 2);
  EXPECT_NE(Read(log).find("publish_hwm"), std::string::npos) << Read(log);
  EXPECT_EQ(RunDaemon({"--frobnicate", "1"}, log), 2);
  EXPECT_NE(Read(log).find("unknown flag --frobnicate"), std::string::npos) << Read(log);
  EXPECT_EQ(RunDaemon({"--pattern-sync", "telepathy"}, log), 2);
  EXPECT_NE(Read(log).find("pattern_sync 'telepathy': expected auto, trigger, timestamp or frame"), std::string::npos)
      << Read(log);
  EXPECT_EQ(RunDaemon({"--source", "replay"}, log), 2);
  EXPECT_NE(Read(log).find("replay_path: expected a session file"), std::string::npos) << Read(log);
  EXPECT_EQ(RunDaemon({"--lossless", "1"}, log), 2);
  EXPECT_NE(Read(log).find("lossless: expected 0 unless the source is replay"), std::string::npos) << Read(log);
  EXPECT_EQ(RunDaemon({"--mesh-step", "0"}, log), 2);
  EXPECT_NE(Read(log).find("mesh_step: expected 1..16"), std::string::npos) << Read(log);
  EXPECT_EQ(RunDaemon({"--publish", "carrier-pigeon://roof", "--seconds", "1"}, log), 2);
  EXPECT_NE(Read(log).find("cannot bind carrier-pigeon://roof"), std::string::npos) << Read(log);
}

// `articula subscribe` against the running daemon: five depth fields become
// files named by 3D frame index, in order, with no gap in the publish
// sequence; with no publisher, one error and exit 2.

TEST(Articulad, SubscribeWritesTheStreamedDepthFields) {
  TempDir dir;
  const std::string endpoint = "ipc://" + (dir.path / "depth.sock").string();
  const pid_t pid = Start({"--publish", endpoint, "--hwm", "100"}, dir.path / "daemon.txt");
  ASSERT_GT(pid, 0);
  const fs::path out = dir.path / "out";
  fs::create_directories(out);
  const int code = RunCli({"subscribe", endpoint, "--count", "5", "-o", out.string(), "--format", "pcd,png"},
                          dir.path / "cli.txt");
  kill(pid, SIGTERM);
  EXPECT_EQ(WaitExit(pid, 15), 0) << Read(dir.path / "daemon.txt");
  EXPECT_EQ(code, 0) << Read(dir.path / "cli.txt");
  EXPECT_NE(Read(dir.path / "cli.txt").find("5 depth fields from " + endpoint + "; 0 gaps"), std::string::npos)
      << Read(dir.path / "cli.txt");
  std::vector<std::string> pcds;
  for (const auto& e : fs::directory_iterator(out))
    if (e.path().extension() == ".pcd") pcds.push_back(e.path().stem().string());
  std::sort(pcds.begin(), pcds.end());
  ASSERT_EQ(pcds.size(), 5u);
  // In order; the daemon may skip a 3D frame at its start (decode warming
  // up: counted in its status), which leaves the publish sequence whole.
  for (size_t k = 1; k < pcds.size(); ++k) EXPECT_GT(std::stoi(pcds[k]), std::stoi(pcds[k - 1]));
  // An organized cloud of the camera's grid: 640 x 480 points of 16 bytes.
  EXPECT_GT(fs::file_size(out / (pcds[0] + ".pcd")), 640u * 480u * 16u);
  EXPECT_TRUE(fs::exists(out / (pcds[0] + ".png")));

  EXPECT_EQ(RunCli({"subscribe", "ipc://" + (dir.path / "nobody.sock").string(), "--timeout", "0.5"},
                   dir.path / "cli2.txt"),
            2);
  EXPECT_NE(Read(dir.path / "cli2.txt").find("no depth field from"), std::string::npos) << Read(dir.path / "cli2.txt");
}

TEST(Articulad, CheckConfigChecksTheShippedDefault) {
  TempDir dir;
  EXPECT_EQ(RunDaemon({"--config", ARTICULA_DEFAULT_CONFIG, "--check-config"}, dir.path / "log.txt"), 0)
      << Read(dir.path / "log.txt");
}

}  // namespace
