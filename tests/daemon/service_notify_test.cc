// ServiceNotifier against the real protocol: the test plays the service
// manager, binding an AF_UNIX datagram socket (a file path, and a name in the
// abstract namespace), pointing NOTIFY_SOCKET at it and reading back each
// datagram libsystemd sends, byte for byte. The watchdog interval comes from
// WATCHDOG_USEC and WATCHDOG_PID as systemd sets them.
#include "daemon/service_notify.h"

#include <sys/socket.h>
#include <sys/time.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <optional>
#include <string>

#include <gtest/gtest.h>

namespace articula::daemon {
namespace {

using std::chrono::microseconds;

// The listening end: a bound datagram socket, removed with its directory.
class NotifyListener {
 public:
  // name: "/path" for a file system socket, "@name" for the abstract namespace.
  explicit NotifyListener(const std::string& name) : name_(name) {
    fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    if (fd_ < 0) return;
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    if (name.size() >= sizeof(addr.sun_path)) return;
    std::memcpy(addr.sun_path, name.data(), name.size());
    socklen_t length = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + name.size());
    if (name[0] == '@') {
      addr.sun_path[0] = '\0';  // abstract: no file, and the length counts, not a terminator
    } else {
      length += 1;
    }
    if (::bind(fd_, reinterpret_cast<const sockaddr*>(&addr), length) != 0) return;
    timeval timeout{2, 0};  // a message that never comes fails the test, it does not hang it
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof(timeout));
    bound_ = true;
  }
  ~NotifyListener() {
    if (fd_ >= 0) ::close(fd_);
    if (bound_ && name_[0] == '/') ::unlink(name_.c_str());
  }
  NotifyListener(const NotifyListener&) = delete;
  NotifyListener& operator=(const NotifyListener&) = delete;

  bool bound() const { return bound_; }

  // The next datagram, waiting up to 2 s; nullopt on timeout.
  std::optional<std::string> Receive() { return Read(0); }
  // Whether a datagram is waiting now (without waiting for one).
  bool HasPending() { return Read(MSG_DONTWAIT | MSG_PEEK).has_value(); }

 private:
  std::optional<std::string> Read(int flags) {
    char buffer[4096];
    const ssize_t n = ::recv(fd_, buffer, sizeof(buffer), flags);
    if (n < 0) return std::nullopt;
    return std::string(buffer, static_cast<size_t>(n));
  }

  std::string name_;
  int fd_ = -1;
  bool bound_ = false;
};

uint64_t MonotonicMicroseconds() {
  timespec now{};
  clock_gettime(CLOCK_MONOTONIC, &now);
  return static_cast<uint64_t>(now.tv_sec) * 1'000'000u + static_cast<uint64_t>(now.tv_nsec) / 1000u;
}

// Each test starts with the three variables unset and a private directory for
// socket files, and leaves the environment as it found it.
class ServiceNotifierTest : public ::testing::Test {
 protected:
  static constexpr const char* kVariables[] = {"NOTIFY_SOCKET", "WATCHDOG_USEC", "WATCHDOG_PID"};

  void SetUp() override {
    for (int i = 0; i < 3; ++i) {
      if (const char* v = std::getenv(kVariables[i])) saved_[i] = v;
      ::unsetenv(kVariables[i]);
    }
    char pattern[] = "/tmp/articula-notify-XXXXXX";
    ASSERT_NE(::mkdtemp(pattern), nullptr) << std::strerror(errno);
    dir_ = pattern;
  }
  void TearDown() override {
    for (int i = 0; i < 3; ++i) {
      if (saved_[i]) {
        ::setenv(kVariables[i], saved_[i]->c_str(), 1);
      } else {
        ::unsetenv(kVariables[i]);
      }
    }
    ::rmdir(dir_.c_str());
  }

  std::string SocketPath() const { return dir_ + "/notify"; }
  static std::string AbstractName() {
    return "@articula-notify-test-" + std::to_string(::getpid()) + "-" + std::to_string(MonotonicMicroseconds());
  }

  std::optional<std::string> saved_[3];
  std::string dir_;
};

TEST_F(ServiceNotifierTest, OutsideSystemdEveryCallIsANoOp) {
  ServiceNotifier notifier;
  EXPECT_FALSE(notifier.enabled());
  EXPECT_EQ(notifier.socket(), "");
  EXPECT_EQ(notifier.watchdog_interval(), microseconds(0));
  EXPECT_TRUE(notifier.Ready("capturing").ok());
  EXPECT_TRUE(notifier.Status("anything").ok());
  EXPECT_TRUE(notifier.Reloading().ok());
  EXPECT_TRUE(notifier.Watchdog().ok());
  EXPECT_TRUE(notifier.Stopping().ok());
}

TEST_F(ServiceNotifierTest, SendsReadyStatusAndStoppingToAPathSocket) {
  NotifyListener manager(SocketPath());
  ASSERT_TRUE(manager.bound()) << std::strerror(errno);
  ASSERT_EQ(::setenv("NOTIFY_SOCKET", SocketPath().c_str(), 1), 0);
  ServiceNotifier notifier;
  ASSERT_TRUE(notifier.enabled());
  EXPECT_EQ(notifier.socket(), SocketPath());

  ASSERT_TRUE(notifier.Ready("capturing: sim, ps3+2, publishing on tcp://127.0.0.1:5555").ok());
  EXPECT_EQ(manager.Receive(), "READY=1\nSTATUS=capturing: sim, ps3+2, publishing on tcp://127.0.0.1:5555");
  ASSERT_TRUE(notifier.Status("200 frames/s in, 40 3D frames/s out").ok());
  EXPECT_EQ(manager.Receive(), "STATUS=200 frames/s in, 40 3D frames/s out");
  ASSERT_TRUE(notifier.Stopping().ok());
  EXPECT_EQ(manager.Receive(), "STOPPING=1");
  ASSERT_TRUE(notifier.Ready("").ok());
  EXPECT_EQ(manager.Receive(), "READY=1");
  EXPECT_FALSE(manager.HasPending());
}

// A newline in a status would start a second assignment (e.g. a stray
// "READY=1" from a message text); it becomes a space.
TEST_F(ServiceNotifierTest, StatusIsKeptToOneLine) {
  NotifyListener manager(SocketPath());
  ASSERT_TRUE(manager.bound());
  ASSERT_EQ(::setenv("NOTIFY_SOCKET", SocketPath().c_str(), 1), 0);
  ServiceNotifier notifier;
  ASSERT_TRUE(notifier.Status("camera lost\nSTOPPING=1\r\n").ok());
  EXPECT_EQ(manager.Receive(), "STATUS=camera lost STOPPING=1  ");
  ASSERT_TRUE(notifier.Ready("a\nb").ok());
  EXPECT_EQ(manager.Receive(), "READY=1\nSTATUS=a b");
}

TEST_F(ServiceNotifierTest, SendsToAnAbstractNamespaceSocket) {
  const std::string name = AbstractName();
  NotifyListener manager(name);
  ASSERT_TRUE(manager.bound()) << std::strerror(errno);
  ASSERT_EQ(::setenv("NOTIFY_SOCKET", name.c_str(), 1), 0);
  ServiceNotifier notifier;
  ASSERT_TRUE(notifier.enabled());
  ASSERT_TRUE(notifier.Ready("up").ok());
  EXPECT_EQ(manager.Receive(), "READY=1\nSTATUS=up");
  ASSERT_TRUE(notifier.Stopping().ok());
  EXPECT_EQ(manager.Receive(), "STOPPING=1");
}

// Reloading carries CLOCK_MONOTONIC in microseconds, as systemd 253's
// Type=notify-reload requires; READY=1 then ends the reload.
TEST_F(ServiceNotifierTest, ReloadingThenReadyAgain) {
  NotifyListener manager(SocketPath());
  ASSERT_TRUE(manager.bound());
  ASSERT_EQ(::setenv("NOTIFY_SOCKET", SocketPath().c_str(), 1), 0);
  ServiceNotifier notifier;
  const uint64_t before = MonotonicMicroseconds();
  ASSERT_TRUE(notifier.Reloading().ok());
  const uint64_t after = MonotonicMicroseconds();
  const std::optional<std::string> message = manager.Receive();
  ASSERT_TRUE(message.has_value());
  const std::string prefix = "RELOADING=1\nMONOTONIC_USEC=";
  ASSERT_EQ(message->substr(0, prefix.size()), prefix) << *message;
  const std::string digits = message->substr(prefix.size());
  ASSERT_FALSE(digits.empty());
  ASSERT_EQ(digits.find_first_not_of("0123456789"), std::string::npos) << *message;
  const uint64_t usec = std::stoull(digits);
  EXPECT_GE(usec, before);
  EXPECT_LE(usec, after);
  ASSERT_TRUE(notifier.Ready("config reloaded").ok());
  EXPECT_EQ(manager.Receive(), "READY=1\nSTATUS=config reloaded");
}

TEST_F(ServiceNotifierTest, WatchdogIntervalAndPingWhenAskedForByPid) {
  NotifyListener manager(SocketPath());
  ASSERT_TRUE(manager.bound());
  ASSERT_EQ(::setenv("NOTIFY_SOCKET", SocketPath().c_str(), 1), 0);
  ASSERT_EQ(::setenv("WATCHDOG_USEC", "5000000", 1), 0);
  ASSERT_EQ(::setenv("WATCHDOG_PID", std::to_string(::getpid()).c_str(), 1), 0);
  ServiceNotifier notifier;
  EXPECT_EQ(notifier.watchdog_interval(), microseconds(5'000'000));
  ASSERT_TRUE(notifier.Watchdog().ok());
  EXPECT_EQ(manager.Receive(), "WATCHDOG=1");
  ASSERT_TRUE(notifier.Watchdog().ok());
  EXPECT_EQ(manager.Receive(), "WATCHDOG=1");
  EXPECT_FALSE(manager.HasPending());
}

// The odd value is passed through as is, not rounded to seconds.
TEST_F(ServiceNotifierTest, WatchdogIntervalIsExactAndPidIsOptional) {
  ASSERT_EQ(::setenv("WATCHDOG_USEC", "2500123", 1), 0);
  ServiceNotifier notifier;
  EXPECT_FALSE(notifier.enabled());
  EXPECT_EQ(notifier.watchdog_interval(), microseconds(2'500'123));
}

// WATCHDOG_PID names another process (the variables were inherited from a
// parent that is the watched one): no interval, and Watchdog() sends nothing.
TEST_F(ServiceNotifierTest, NoWatchdogForAnotherProcess) {
  NotifyListener manager(SocketPath());
  ASSERT_TRUE(manager.bound());
  ASSERT_EQ(::setenv("NOTIFY_SOCKET", SocketPath().c_str(), 1), 0);
  ASSERT_EQ(::setenv("WATCHDOG_USEC", "5000000", 1), 0);
  ASSERT_EQ(::setenv("WATCHDOG_PID", std::to_string(::getpid() + 1).c_str(), 1), 0);
  ServiceNotifier notifier;
  EXPECT_EQ(notifier.watchdog_interval(), microseconds(0));
  ASSERT_TRUE(notifier.Watchdog().ok());
  EXPECT_FALSE(manager.HasPending());
}

TEST_F(ServiceNotifierTest, NoWatchdogWithoutOrWithAMalformedInterval) {
  ASSERT_EQ(::setenv("NOTIFY_SOCKET", SocketPath().c_str(), 1), 0);
  EXPECT_EQ(ServiceNotifier().watchdog_interval(), microseconds(0));
  ASSERT_EQ(::setenv("WATCHDOG_USEC", "five seconds", 1), 0);
  EXPECT_EQ(ServiceNotifier().watchdog_interval(), microseconds(0));
}

// NOTIFY_SOCKET set but nobody listening there: an error naming the message
// and the socket, never a crash or a hang.
TEST_F(ServiceNotifierTest, MissingSocketIsAnErrorNamingIt) {
  ASSERT_EQ(::setenv("NOTIFY_SOCKET", SocketPath().c_str(), 1), 0);
  ServiceNotifier notifier;
  ASSERT_TRUE(notifier.enabled());
  const Status s = notifier.Ready("up");
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("READY=1"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find(SocketPath()), std::string::npos) << s.message();
}

}  // namespace
}  // namespace articula::daemon
