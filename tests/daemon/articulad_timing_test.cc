// articulad's real-time behaviour, measured on its own: ctest runs this
// executable with nothing beside it (RUN_SERIAL), because a test asserting
// "nothing dropped, nothing skipped" in real time fails for reasons of its
// own when other tests take the CPU (the speech tests' Festival and
// PocketSphinx runs, for one).
#include <csignal>

#include <gtest/gtest.h>
#include <zmq.h>

#include "tests/daemon/daemon_process.h"
#include "tests/support/test_data.h"

namespace articula {
namespace {

using testing::Read;
using testing::RunCli;
using testing::Start;
using TempDir = testing::ScratchDir;
using testing::WaitExit;

const std::string& Session() { return testing::HelloSession(); }
std::string Ipc(const TempDir& dir, const std::string& name) { return "ipc://" + (dir.path / name).string(); }

TEST(ArticuladReplay, ASubscriberThatStopsReadingSlowsNothing) {
  TempDir dir("_slow");
  const std::string pub = Ipc(dir, "pub"), ctl = Ipc(dir, "ctl");
  const pid_t pid = Start({"--source", "replay", "--replay", Session(), "--loop", "1", "--publish", pub, "--hwm", "4",
                           "--texture", "1", "--control", ctl},
                          dir.path / "daemon.txt");
  ASSERT_GT(pid, 0);
  // Subscribes to everything, then never reads.
  void* ctx = zmq_ctx_new();
  void* stuck = zmq_socket(ctx, ZMQ_SUB);
  const int small = 2;
  zmq_setsockopt(stuck, ZMQ_RCVHWM, &small, sizeof small);
  zmq_setsockopt(stuck, ZMQ_SUBSCRIBE, "", 0);
  zmq_connect(stuck, pub.c_str());
  // The one that reads gets 60 consecutive fields (1.5 s) with no gap.
  const int code = RunCli({"subscribe", pub, "--count", "60"}, dir.path / "sub.txt");
  EXPECT_EQ(code, 0) << Read(dir.path / "sub.txt");
  EXPECT_NE(Read(dir.path / "sub.txt").find("60 depth fields from " + pub + "; 0 gaps"), std::string::npos)
      << Read(dir.path / "sub.txt");
  ASSERT_EQ(RunCli({"ctl", ctl, "status", "--json"}, dir.path / "status.json"), 0);
  const std::string status = Read(dir.path / "status.json");
  for (const char* none : {"\"framesDroppedNoSlot\": \"0\"", "\"framesDroppedQueueFull\": \"0\"",
                           "\"decodeSkippedBehind\": \"0\""})
    EXPECT_NE(status.find(none), std::string::npos) << none << " in " << status << Read(dir.path / "daemon.txt");
  kill(pid, SIGTERM);
  EXPECT_EQ(WaitExit(pid, 15), 0) << Read(dir.path / "daemon.txt");
  const int linger = 0;
  zmq_setsockopt(stuck, ZMQ_LINGER, &linger, sizeof linger);
  zmq_close(stuck);
  zmq_ctx_term(ctx);
}

}  // namespace
}  // namespace articula
