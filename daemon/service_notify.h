// The daemon's side of systemd's notify protocol (sd_notify(3)): it tells the
// service manager when it is ready, what it is doing (STATUS=, shown by
// systemctl status), when it reloads or stops, and, with WatchdogSec= in the
// unit, that it is still alive (WATCHDOG=1). Each message is one datagram of
// newline-separated VAR=value lines sent to the AF_UNIX socket named by
// $NOTIFY_SOCKET (a path, or "@name" in the abstract namespace).
//
// Outside systemd NOTIFY_SOCKET is unset: enabled() is false and every call
// returns Ok at once without a system call, so the daemon calls the notifier
// unconditionally. The environment is read once, at construction.
//
// Watchdog pings are meant to follow the pipeline's progress (see
// daemon/liveness.h), never a timer: the daemon calls Watchdog() only while
// LivenessWatch::Healthy().
#pragma once

#include <chrono>
#include <string>

#include "pipeline/core/status.h"

namespace articula::daemon {

class ServiceNotifier {
 public:
  // Reads NOTIFY_SOCKET, WATCHDOG_USEC and WATCHDOG_PID.
  ServiceNotifier();

  // Whether NOTIFY_SOCKET is set, i.e. a service manager listens.
  bool enabled() const { return !socket_.empty(); }
  // NOTIFY_SOCKET as read at construction ("" outside systemd).
  const std::string& socket() const { return socket_; }
  // WATCHDOG_USEC when the service manager asked this process for pings
  // (WatchdogSec= set and WATCHDOG_PID unset or ours), else 0. systemd's advice
  // is to ping at least twice per interval.
  std::chrono::microseconds watchdog_interval() const { return watchdog_interval_; }

  // READY=1 with STATUS=status (no STATUS line when empty). Sent at start-up
  // once capture runs, and again when a reload is complete.
  articula::Status Ready(const std::string& status);
  // STATUS=text: one line for systemctl status; newlines become spaces.
  articula::Status Status(const std::string& text);
  // RELOADING=1 with MONOTONIC_USEC= (CLOCK_MONOTONIC now, which systemd 253's
  // Type=notify-reload requires and older versions ignore). Follow with Ready().
  articula::Status Reloading();
  // STOPPING=1: shutdown has begun (SIGTERM received).
  articula::Status Stopping();
  // WATCHDOG=1. A no-op when watchdog_interval() is 0.
  articula::Status Watchdog();

 private:
  // Sends one message; the error names the socket and the system's reason.
  articula::Status Send(const std::string& message);

  std::string socket_;
  std::chrono::microseconds watchdog_interval_{0};
};

}  // namespace articula::daemon
