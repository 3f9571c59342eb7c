// articulad: the capture-and-process daemon (daemon/daemon.h), as a
// process: config and flags, signals, and the main loop.
//
//   articulad [--config FILE] [--check-config] [flags]   (--help lists them)
//
// Logs to stderr, one line per event, "articulad: " first (journald adds
// the time). SIGTERM or SIGINT: capture stops, what is in flight goes out, a
// recording is closed, exit 0. SIGHUP: the config file is read again and
// its reloadable fields applied (Daemon::Reload). Exit 2: a bad config or
// flag, a source that cannot be opened or a socket that cannot be bound.
// Exit 1: the source failed, or publishing failed.
//
// Under systemd (Type=notify, deploy/articulad.service): READY=1 once the
// sockets are bound and the source is open and running, STATUS= with the
// rates and drops every status interval, WATCHDOG=1 only while the
// pipeline is alive (LivenessWatch: camera frames and 3D frames advancing),
// RELOADING=1 around SIGHUP, STOPPING=1 on the way out.
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <string>
#include <vector>

#include "daemon/config.h"
#include "daemon/daemon.h"
#include "daemon/liveness.h"
#include "daemon/protobuf_log.h"
#include "daemon/service_notify.h"

namespace {

std::atomic<int> g_stop{0}, g_reload{0};
void OnStop(int s) { g_stop = s; }
void OnReload(int) { g_reload = 1; }

int Fail(const std::string& message) {
  std::fprintf(stderr, "articulad: %s\n", message.c_str());
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace articula;
  // First of all: a SIGTERM or SIGHUP that comes while the daemon is being
  // set up must not kill it (their default action).
  std::signal(SIGTERM, OnStop);
  std::signal(SIGINT, OnStop);
  daemon::FoldProtobufLog();  // what arrives from the network must not flood the journal
  std::signal(SIGHUP, OnReload);
  std::signal(SIGPIPE, SIG_IGN);
  // A file-size limit (ulimit -f, LimitFSIZE=) must end a recording with an
  // error (EFBIG), not the daemon.
  std::signal(SIGXFSZ, SIG_IGN);
  std::string config_path;
  bool check_only = false;
  std::vector<std::string> flags;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--config") {
      if (i + 1 >= argc) return Fail("--config: expected a file");
      config_path = argv[++i];
    } else if (a == "--check-config") {
      check_only = true;
    } else if (a == "--help" || a == "-h") {
      std::printf("usage: articulad [--config FILE] [--check-config] [flags]\n"
                  "flags override the config file's fields (deploy/articulad.yaml documents them):\n%s",
                  daemon::FlagUsage().c_str());
      return 0;
    } else {
      flags.push_back(a);
    }
  }
  const auto load = [&]() -> Expected<daemon::Config> {
    daemon::Config config;
    if (!config_path.empty()) {
      auto c = daemon::ReadConfig(config_path);
      if (!c) return c.status();
      config = *c;
    }
    if (Status s = daemon::ApplyFlags(flags, &config); !s) return s;
    if (Status s = daemon::Validate(config); !s) return Status::Error("config: " + s.message());
    return config;
  };
  auto config = load();
  if (!config) return Fail(config.message());

  // Creating the daemon checks everything a run needs short of running
  // (with --check-config, short of binding the sockets too).
  auto created = daemon::Daemon::Create(*config, check_only);
  if (!created) return Fail(created.message());
  daemon::Daemon& d = **created;
  if (check_only) {
    std::printf("articulad: config is valid\n");
    return 0;
  }
  if (g_stop.load() != 0) return 0;  // stopped while setting up
  std::fprintf(stderr, "articulad: publishing on %s, control on %s; source %s\n", d.publish_endpoint().c_str(),
               d.control_endpoint().c_str(), config->source == "sim" ? "sim" : config->replay_path.c_str());
  daemon::ServiceNotifier systemd;
  const auto notify = [](const Status& s) {
    static bool reported = false;
    if (!s && !reported) {
      reported = true;
      std::fprintf(stderr, "articulad: systemd notification failed: %s\n", s.message().c_str());
    }
  };
  d.Start();
  notify(systemd.Ready(d.StatusLine()));
  using Clock = std::chrono::steady_clock;
  daemon::LivenessWatch liveness;
  const auto ping_every = systemd.watchdog_interval() / 4;
  auto next_ping = Clock::now(), next_systemd_status = Clock::now() + std::chrono::seconds(1);
  bool healthy = true;
  while (!d.finished() && g_stop.load() == 0) {
    d.Tick(20);
    const auto now = Clock::now();
    const daemon::DataflowStatus flow = d.flow_status();
    liveness.Update({flow.frames, flow.out, d.running() && !d.finished()}, now);
    const bool alive = liveness.Healthy(now);
    if (alive != healthy) {
      std::fprintf(stderr, "articulad: pipeline %s\n", alive ? "alive again" : ("stalled: " + liveness.reason()).c_str());
      healthy = alive;
    }
    if (alive && ping_every.count() > 0 && now >= next_ping) {
      notify(systemd.Watchdog());
      next_ping = now + ping_every;
    }
    if (systemd.enabled() && now >= next_systemd_status) {
      notify(systemd.Status(d.StatusLine()));
      next_systemd_status = now + std::chrono::seconds(1);
    }
    if (g_reload.exchange(0) != 0) {
      notify(systemd.Reloading());
      auto fresh = load();
      if (!fresh) {
        std::fprintf(stderr, "articulad: reload refused, keeping the running config: %s\n", fresh.message().c_str());
      } else {
        d.Reload(*fresh);
      }
      notify(systemd.Ready(d.StatusLine()));
    }
  }
  if (g_stop.load() != 0) std::fprintf(stderr, "articulad: signal %d: stopping\n", g_stop.load());
  notify(systemd.Stopping());
  const Status end = d.Shutdown();
  const daemon::DataflowStatus s = d.flow_status();
  std::fprintf(stderr, "articulad: stopped: %llu frames, %llu 3D frames out%s%s\n",
               static_cast<unsigned long long>(s.frames), static_cast<unsigned long long>(s.out),
               g_stop.load() != 0 ? "" : "; the source ended: ", g_stop.load() != 0 ? "" : end.message().c_str());
  if (g_stop.load() == 0 && d.source_failed()) return 1;
  return d.publish_errors() == 0 ? 0 : 1;
}
