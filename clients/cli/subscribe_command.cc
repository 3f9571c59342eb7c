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

#include "articula/stream.pb.h"
#include "clients/cli/args.h"
#include "clients/cli/commands.h"
#include "pipeline/io/depth_encoding.h"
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

// One multipart message, or none within timeout_ms.
std::vector<std::string> Receive(void* socket, int timeout_ms) {
  zmq_pollitem_t item{socket, 0, ZMQ_POLLIN, 0};
  if (zmq_poll(&item, 1, timeout_ms) <= 0) return {};
  std::vector<std::string> parts;
  int more = 1;
  while (more) {
    zmq_msg_t m;
    zmq_msg_init(&m);
    if (zmq_msg_recv(&m, socket, 0) < 0) break;
    parts.emplace_back(static_cast<const char*>(zmq_msg_data(&m)), zmq_msg_size(&m));
    zmq_msg_close(&m);
    size_t size = sizeof more;
    zmq_getsockopt(socket, ZMQ_RCVMORE, &more, &size);
  }
  return parts;
}

// The depth field a message carries, or why it cannot be read.
Status Decode(const std::vector<std::string>& parts, proto::DepthFieldHeader* h, DepthField* depth) {
  if (parts.size() < 3) return Status::Error("a message of " + std::to_string(parts.size()) + " parts, expected 3 or 4");
  if (!h->ParseFromString(parts[1])) return Status::Error("a header that is not a DepthFieldHeader");
  if (h->depth_bytes() != parts[2].size() || (h->texture_bytes() > 0) != (parts.size() > 3) ||
      (parts.size() > 3 && h->texture_bytes() != parts[3].size()))
    return Status::Error("payload sizes that differ from the header's");
  const io::DepthEncoding e{static_cast<int>(h->width()), static_cast<int>(h->height()), h->z_unit_mm(),
                            h->fx(), h->fy(), h->cx(), h->cy()};
  const std::vector<uint8_t> z(parts[2].begin(), parts[2].end());
  if (parts.size() > 3) {
    const std::vector<uint8_t> t(parts[3].begin(), parts[3].end());
    return io::DecodeDepth(e, z, &t, depth);
  }
  return io::DecodeDepth(e, z, nullptr, depth);
}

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
    const std::vector<std::string> parts = Receive(s.socket, timeout_ms);
    if (parts.empty()) {
      if (received == 0) return Fail("no depth field from " + endpoint + " within " + args->Get("--timeout", "10") + " s");
      break;  // the publisher went quiet
    }
    proto::DepthFieldHeader h;
    DepthField depth;
    if (Status st = Decode(parts, &h, &depth); !st) {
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
