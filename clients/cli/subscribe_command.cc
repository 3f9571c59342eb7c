// articula subscribe: receives articulad's depth topic and writes each
// depth field to files named by its 3D frame index, reporting gaps (from
// the publish sequence) as they happen.
//
//   articula subscribe ENDPOINT [--count N] [--timeout S] [-o DIR] [--format pcd,ply,png]
#include <cinttypes>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include <zmq.h>

#include "clients/cli/args.h"
#include "clients/cli/commands.h"
#include "clients/stream/depth_stream.h"
#include "pipeline/io/output_files.h"

namespace articula::cli {

namespace {

int Fail(const std::string& message) {
  std::fprintf(stderr, "articula subscribe: error: %s\n", message.c_str());
  return 2;
}

// A ZeroMQ context and SUB socket, closed on every way out.
struct Socket {
  void* context = zmq_ctx_new();
  void* socket = zmq_socket(context, ZMQ_SUB);
  ~Socket() {
    const int linger = 0;
    zmq_setsockopt(socket, ZMQ_LINGER, &linger, sizeof linger);
    zmq_close(socket);
    zmq_ctx_term(context);
  }
};

}  // namespace

int SubscribeCommand(int argc, char** argv) {
  auto args = ParseArgs(argc, argv, 1, {"--count", "--timeout", "-o", "--format", "--topic"}, {"--help", "-h"}, {});
  if (!args) return Fail(args.message());
  if (args->Has("--help") || args->Has("-h")) {
    std::printf("usage: articula subscribe ENDPOINT [--count N] [--timeout S] [-o DIR] [--format pcd,ply,png]\n"
                "  receives articulad's depth topic; with -o writes DIR/NNNNNN.<format> per 3D frame\n");
    return 0;
  }
  if (args->positional.size() != 1) return Fail("expected one ENDPOINT (e.g. tcp://127.0.0.1:5555)");
  const std::string endpoint = args->positional[0];
  if (args->Get("--topic", "depth") != "depth") return Fail("--topic: only 'depth' is published so far");
  auto count = args->GetInt("--count", 0);
  if (!count || *count < 0) return Fail("--count: expected a number >= 0 (0: until the timeout)");
  auto timeout = args->GetDouble("--timeout", 10);
  if (!timeout || !(*timeout > 0)) return Fail("--timeout: expected seconds > 0");
  const std::string dir = args->Get("-o");
  std::vector<std::string> formats;
  {
    std::stringstream list(args->Get("--format", "pcd"));
    for (std::string f; std::getline(list, f, ',');) formats.push_back(f);
  }
  if (!dir.empty()) {
    std::vector<std::string> probe;
    for (const auto& f : formats) probe.push_back((std::filesystem::path(dir) / ("000000." + f)).string());
    if (Status s = io::CheckOutputPaths(probe); !s) return Fail(s.message());
  }

  Socket s;
  if (zmq_connect(s.socket, endpoint.c_str()) != 0)
    return Fail("cannot connect to " + endpoint + ": " + zmq_strerror(zmq_errno()));
  zmq_setsockopt(s.socket, ZMQ_SUBSCRIBE, "depth", 5);
  uint64_t received = 0, gaps = 0, missing = 0, bad = 0, last = 0;
  const int timeout_ms = static_cast<int>(*timeout * 1000);
  while (*count == 0 || received < static_cast<uint64_t>(*count)) {
    const std::vector<std::string> parts = stream::ReceiveMessage(s.socket, timeout_ms);
    if (parts.empty()) {
      if (received == 0) return Fail("no depth field from " + endpoint + " within " + args->Get("--timeout", "10") + " s");
      break;  // the publisher went quiet
    }
    proto::DepthFieldHeader h;
    DepthField depth;
    if (Status st = stream::DecodeDepthMessage(parts, &h, &depth); !st) {
      ++bad;
      std::fprintf(stderr, "articula subscribe: warning: skipped %s\n", st.message().c_str());
      continue;
    }
    if (received > 0 && h.publish_sequence() != last + 1) {
      ++gaps;
      missing += h.publish_sequence() - last - 1;
      std::fprintf(stderr, "articula subscribe: gap: %" PRIu64 " messages missing before 3D frame %" PRIu64 "\n",
                   h.publish_sequence() - last - 1, h.frame_index());
    }
    last = h.publish_sequence();
    ++received;
    if (!dir.empty()) {
      char stem[32];
      std::snprintf(stem, sizeof stem, "%06" PRIu64, h.frame_index());
      std::vector<std::string> outputs;
      for (const auto& f : formats) outputs.push_back((std::filesystem::path(dir) / (std::string(stem) + "." + f)).string());
      if (Status st = io::WriteOutputs(depth, mesh::GridMeshOptions(), outputs); !st) return Fail(st.message());
    }
  }
  std::printf("articula subscribe: %" PRIu64 " depth fields from %s; %" PRIu64 " gaps (%" PRIu64
              " missing), %" PRIu64 " unreadable\n",
              received, endpoint.c_str(), gaps, missing, bad);
  return 0;
}

}  // namespace articula::cli
