// ControlServer and ControlClient over a real ZeroMQ ipc socket: a request
// over the 64 KiB limit gets ok = false and an error naming its size and
// the limit, and the next request is answered; one over ZeroMQ's message
// limit gets no reply, so the client's bounded wait ends in an error naming
// the endpoint, and its next request is answered again.
#include "daemon/control_server.h"

#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "clients/stream/control_client.h"

namespace articula::daemon {
namespace {

// A server on its own thread whose handler answers every request with
// ok = true and a status carrying how many it handled.
struct Server {
  std::unique_ptr<ControlServer> control;
  std::atomic<bool> stop{false};
  std::atomic<int> handled{0};
  std::thread thread;
  explicit Server(const std::string& endpoint) {
    auto c = ControlServer::Create(endpoint);
    EXPECT_TRUE(c) << c.message();
    if (!c) return;
    control = std::move(*c);
    thread = std::thread([this] {
      while (!stop.load())
        control->Serve(10, [this](const proto::ControlRequest&, proto::ControlReply* reply) {
          reply->set_ok(true);
          reply->mutable_status()->set_frames(static_cast<uint64_t>(++handled));
        });
    });
  }
  ~Server() {
    stop = true;
    if (thread.joinable()) thread.join();
  }
};

std::string Endpoint(const std::string& name) {
  return "ipc://" + (std::filesystem::temp_directory_path() /
                     ("articula_control_" + std::to_string(::getpid()) + "_" + name))
                        .string();
}

proto::ControlRequest StatusRequest() {
  proto::ControlRequest r;
  r.mutable_status();
  return r;
}

TEST(ControlServer, ARequestOverTheLimitIsAnsweredWithItsSizeAndTheNextOneToo) {
  const std::string endpoint = Endpoint("big");
  Server server(endpoint);
  ASSERT_TRUE(server.control);
  stream::ControlClient client(endpoint, 10000);
  const std::string big(100 * 1024, 'x');
  auto reply = client.RequestBytes(big);
  ASSERT_TRUE(reply) << reply.message();
  EXPECT_FALSE(reply->ok());
  EXPECT_NE(reply->error().find("102400 bytes"), std::string::npos) << reply->error();
  EXPECT_NE(reply->error().find("65536"), std::string::npos) << reply->error();
  // The handler was asked only for the status the reply carries.
  EXPECT_EQ(reply->status().frames(), 1u);

  // A well-formed request that big (a record_start path) is refused the same way.
  proto::ControlRequest long_path;
  long_path.mutable_record_start()->set_path(std::string(70 * 1024, 'p'));
  auto refused = client.Request(long_path);
  ASSERT_TRUE(refused) << refused.message();
  EXPECT_FALSE(refused->ok());
  EXPECT_NE(refused->error().find("over the limit"), std::string::npos) << refused->error();

  auto status = client.Request(StatusRequest());
  ASSERT_TRUE(status) << status.message();
  EXPECT_TRUE(status->ok());
  EXPECT_EQ(status->status().frames(), 3u);
}

TEST(ControlServer, ARequestOverZeroMqsLimitTimesOutNamingTheEndpointAndTheNextIsAnswered) {
  const std::string endpoint = Endpoint("huge");
  Server server(endpoint);
  ASSERT_TRUE(server.control);
  {
    stream::ControlClient client(endpoint, 1500);
    auto reply = client.RequestBytes(std::string(static_cast<size_t>(kMaxMessageBytes) + 1, 'x'));
    ASSERT_FALSE(reply);
    EXPECT_NE(reply.message().find("no reply from " + endpoint), std::string::npos) << reply.message();
    // The client reopened its socket: the same client goes on.
    auto status = client.Request(StatusRequest());
    ASSERT_TRUE(status) << status.message();
    EXPECT_TRUE(status->ok());
  }
  EXPECT_EQ(server.handled.load(), 1);
}

TEST(ControlClient, NoDaemonIsAnErrorNamingTheEndpointWithinTheTimeout) {
  const std::string endpoint = Endpoint("nobody");
  stream::ControlClient client(endpoint, 300);
  auto reply = client.Request(StatusRequest());
  ASSERT_FALSE(reply);
  EXPECT_NE(reply.message().find("no reply from " + endpoint + " within 0.3 s"), std::string::npos)
      << reply.message();
}

}  // namespace
}  // namespace articula::daemon
