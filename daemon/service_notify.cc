// ServiceNotifier over libsystemd: sd_notify() sends, sd_watchdog_enabled()
// reads and checks WATCHDOG_USEC and WATCHDOG_PID. See service_notify.h.
#include "daemon/service_notify.h"

#include <systemd/sd-daemon.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <ctime>

namespace articula::daemon {
namespace {

// A value for one VAR=value line: a newline would start a new assignment.
std::string OneLine(std::string text) {
  for (char& c : text) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  return text;
}

}  // namespace

ServiceNotifier::ServiceNotifier() {
  if (const char* s = std::getenv("NOTIFY_SOCKET"); s != nullptr) socket_ = s;
  uint64_t usec = 0;
  // > 0: pings wanted from this process; 0: none asked for; < 0: a malformed
  // variable, which we treat as none asked for.
  if (sd_watchdog_enabled(/*unset_environment=*/0, &usec) > 0) {
    watchdog_interval_ = std::chrono::microseconds(static_cast<int64_t>(usec));
  }
}

articula::Status ServiceNotifier::Ready(const std::string& status) {
  if (status.empty()) return Send("READY=1");
  return Send("READY=1\nSTATUS=" + OneLine(status));
}

articula::Status ServiceNotifier::Status(const std::string& text) { return Send("STATUS=" + OneLine(text)); }

articula::Status ServiceNotifier::Reloading() {
  if (!enabled()) return articula::Status::Ok();
  timespec now{};
  clock_gettime(CLOCK_MONOTONIC, &now);
  const uint64_t usec = static_cast<uint64_t>(now.tv_sec) * 1'000'000u + static_cast<uint64_t>(now.tv_nsec) / 1000u;
  return Send("RELOADING=1\nMONOTONIC_USEC=" + std::to_string(usec));
}

articula::Status ServiceNotifier::Stopping() { return Send("STOPPING=1"); }

articula::Status ServiceNotifier::Watchdog() {
  if (watchdog_interval_.count() == 0) return articula::Status::Ok();
  return Send("WATCHDOG=1");
}

articula::Status ServiceNotifier::Send(const std::string& message) {
  if (!enabled()) return articula::Status::Ok();
  // Returns > 0 when sent, 0 when NOTIFY_SOCKET has been unset since (nothing
  // listens any more), -errno when the socket is missing or refuses.
  const int r = sd_notify(/*unset_environment=*/0, message.c_str());
  if (r < 0) {
    const std::string first_line = message.substr(0, message.find('\n'));
    return articula::Status::Error("sd_notify " + first_line + " to NOTIFY_SOCKET " + socket_ + ": " +
                                   std::strerror(-r));
  }
  return articula::Status::Ok();
}

}  // namespace articula::daemon
