// articulad under load, as a process on a replayed session of the virtual
// rig, printing JSON (docs/PERFORMANCE.md, "articulad"):
//   1. real time: the session looped at its recorded 200 Hz for --seconds,
//      a subscriber attached to every topic (depth, mesh, status) and
//      recording on: camera frames dropped (target 0), 3D frames out,
//      latency p50 / p99 (last camera frame of a group in -> its mesh
//      published; targets 10 / 25 ms on 2 cores), the daemon's CPU use and
//      peak memory (from wait4), what the recording holds;
//   2. lossless: the same session as fast as the pipeline goes, every group
//      processed, the subscriber attached: the sustained 3D frames per second.
// With --registration the real-time run has the live registration stage on
// (reference: the session's 3D frame 0) and reports it too: 3D frames
// registered, dropped behind and failed of those out, registration latency
// p50 / p99 (last camera frame of a group in -> its registration
// published), the registration's own compute time, what the subscriber got.
//
//   articula_bench_daemon [--session S.mcap | --simulate-seconds 10] [--seconds 60] [--lossless-seconds 20]
//                         [--registration] [--articulad PATH] [--articula PATH] [--keep DIR]
//
// Without --session it first makes one with `articula simulate`.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include <zmq.h>

#include "articula/control.pb.h"
#include "articula/registration.pb.h"
#include "articula/stream.pb.h"
#include "clients/stream/control_client.h"
#include "clients/stream/depth_stream.h"
#include "daemon/latency_window.h"

extern char** environ;

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

pid_t Spawn(const std::vector<std::string>& args, const fs::path& log) {
  std::vector<std::string> all = args;
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 2, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  return rc == 0 ? pid : -1;
}

// A subscriber on every topic, counting messages and publish-sequence gaps.
struct Subscriber {
  std::atomic<bool> stop{false};
  std::atomic<uint64_t> depth{0}, mesh{0}, status{0}, gaps{0}, bytes{0};
  std::atomic<uint64_t> registration{0}, registration_gaps{0}, references{0};
  // Each mesh's latency from its header (published - its group's last frame
  // in, both host monotonic), in arrival order: the first second included.
  std::vector<double> mesh_latency_ms;  // the subscriber thread's until it stops
  std::thread thread;
  explicit Subscriber(const std::string& endpoint) {
    thread = std::thread([this, endpoint] {
      void* ctx = zmq_ctx_new();
      void* sub = zmq_socket(ctx, ZMQ_SUB);
      const int hwm = 1000;
      zmq_setsockopt(sub, ZMQ_RCVHWM, &hwm, sizeof hwm);
      zmq_setsockopt(sub, ZMQ_SUBSCRIBE, "", 0);
      zmq_connect(sub, endpoint.c_str());
      uint64_t last_depth = 0, last_registration = 0;
      bool any = false, any_registration = false;
      while (!stop.load()) {
        const auto parts = articula::stream::ReceiveMessage(sub, 100);
        if (parts.empty()) continue;
        for (const auto& p : parts) bytes += p.size();
        if (parts[0] == "depth") {
          articula::proto::DepthFieldHeader h;
          if (parts.size() > 1 && h.ParseFromString(parts[1])) {
            if (any && h.publish_sequence() != last_depth + 1) gaps += h.publish_sequence() - last_depth - 1;
            any = true;
            last_depth = h.publish_sequence();
          }
          ++depth;
        } else if (parts[0] == "mesh") {
          articula::proto::MeshHeader h;
          if (parts.size() > 1 && h.ParseFromString(parts[1]))
            mesh_latency_ms.push_back(static_cast<double>(h.published_ns() - h.last_frame_arrival_ns()) * 1e-6);
          ++mesh;
        } else if (parts[0] == "status") {
          ++status;
        } else if (parts[0] == "registration") {
          articula::proto::RegisteredFrame f;
          if (parts.size() > 1 && f.ParseFromString(parts[1])) {
            if (any_registration && f.publish_sequence() != last_registration + 1)
              registration_gaps += f.publish_sequence() - last_registration - 1;
            any_registration = true;
            last_registration = f.publish_sequence();
          }
          ++registration;
        } else if (parts[0] == "registration_reference") {
          ++references;
        }
      }
      const int linger = 0;
      zmq_setsockopt(sub, ZMQ_LINGER, &linger, sizeof linger);
      zmq_close(sub);
      zmq_ctx_term(ctx);
    });
  }
  ~Subscriber() {
    stop = true;
    if (thread.joinable()) thread.join();
  }
};

struct Result {
  articula::proto::DaemonStatus status;
  // From the log at the end: frames read in all, and frames in the closed
  // recording (the status is taken a moment before the stop).
  long long frames_at_stop = -1, recorded_at_stop = -1;
  double wall_s = 0, cpu_s = 0, peak_mb = 0;
  int exit_code = -1;
  uint64_t sub_depth = 0, sub_mesh = 0, sub_gaps = 0, sub_registration = 0, sub_registration_gaps = 0,
           sub_references = 0;
  double sub_mb_per_s = 0;
  std::vector<double> mesh_latency_ms;  // per mesh, in order
};


bool RunDaemon(const std::string& articulad, const std::vector<std::string>& extra, double seconds, const fs::path& dir,
               const std::string& name, Result* r) {
  const std::string pub = "ipc://" + (dir / (name + ".pub")).string();
  const std::string ctl = "ipc://" + (dir / (name + ".ctl")).string();
  std::vector<std::string> args = {articulad, "--publish", pub, "--control", ctl, "--wait-subscribers", "1",
                                   "--log-interval", "10"};
  args.insert(args.end(), extra.begin(), extra.end());
  const fs::path log = dir / (name + ".log");
  const pid_t pid = Spawn(args, log);
  if (pid < 0) return false;
  Subscriber sub(pub);
  articula::stream::ControlClient control(ctl, 5000);
  articula::proto::ControlRequest status;
  status.mutable_status();
  // Started once the subscriber is in: measure from the first frame.
  const auto t_wait = Clock::now();
  for (;;) {
    auto reply = control.Request(status);
    if (reply && reply->status().frames() > 0) break;
    if (Clock::now() - t_wait > std::chrono::seconds(30)) {
      std::fprintf(stderr, "bench: %s did not start (log: %s)\n", name.c_str(), log.c_str());
      kill(pid, SIGKILL);
      return false;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  const auto t0 = Clock::now();
  std::this_thread::sleep_until(t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds)));
  auto reply = control.Request(status);
  r->wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
  if (!reply) {
    std::fprintf(stderr, "bench: %s\n", reply.message().c_str());
    kill(pid, SIGKILL);
    return false;
  }
  r->status = reply->status();
  r->sub_depth = sub.depth;
  r->sub_mesh = sub.mesh;
  r->sub_gaps = sub.gaps;
  r->sub_registration = sub.registration;
  r->sub_registration_gaps = sub.registration_gaps;
  r->sub_references = sub.references;
  r->sub_mb_per_s = static_cast<double>(sub.bytes) / 1e6 / r->wall_s;
  kill(pid, SIGTERM);
  sub.stop = true;
  sub.thread.join();
  r->mesh_latency_ms = sub.mesh_latency_ms;
  int wstatus = 0;
  rusage usage{};
  wait4(pid, &wstatus, 0, &usage);
  r->exit_code = WIFEXITED(wstatus) ? WEXITSTATUS(wstatus) : 128 + WTERMSIG(wstatus);
  r->cpu_s = static_cast<double>(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
             1e-6 * static_cast<double>(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
  r->peak_mb = static_cast<double>(usage.ru_maxrss) / 1024.0;
  std::FILE* f = std::fopen(log.c_str(), "r");
  char line[1024];
  while (f && std::fgets(line, sizeof line, f)) {
    const std::string l = line;
    if (const size_t at = l.find("articulad: stopped: "); at != std::string::npos)
      r->frames_at_stop = std::atoll(l.c_str() + at + 20);
    if (const size_t at = l.find(".mcap, "); at != std::string::npos && l.find("recording closed") != std::string::npos)
      r->recorded_at_stop = std::atoll(l.c_str() + at + 7);
  }
  if (f) std::fclose(f);
  return true;
}

std::string Arg(int argc, char** argv, const std::string& name, const std::string& fallback) {
  for (int i = 1; i + 1 < argc; ++i)
    if (argv[i] == name) return argv[i + 1];
  return fallback;
}

bool Has(int argc, char** argv, const std::string& name) {
  for (int i = 1; i < argc; ++i)
    if (argv[i] == name) return true;
  return false;
}

}  // namespace

int main(int argc, char** argv) {
  const fs::path self = fs::canonical("/proc/self/exe").parent_path();
  const std::string articulad = Arg(argc, argv, "--articulad", (self / "../daemon/articulad").string());
  const std::string articula = Arg(argc, argv, "--articula", (self / "../clients/cli/articula").string());
  const double seconds = std::stod(Arg(argc, argv, "--seconds", "60"));
  const double lossless_seconds = std::stod(Arg(argc, argv, "--lossless-seconds", "20"));
  const std::string keep = Arg(argc, argv, "--keep", "");
  const bool registration = Has(argc, argv, "--registration");
  const fs::path dir = keep.empty() ? fs::temp_directory_path() / ("articula_bench_daemon_" + std::to_string(getpid()))
                                    : fs::path(keep);
  fs::create_directories(dir);
  std::string session = Arg(argc, argv, "--session", "");
  if (session.empty()) {
    session = (dir / "session.mcap").string();
    const std::string sim_seconds = Arg(argc, argv, "--simulate-seconds", "10");
    std::fprintf(stderr, "bench: making a %s s session with articula simulate\n", sim_seconds.c_str());
    const pid_t pid = Spawn({articula, "simulate", "--text",
                             "the birch canoe slid on the smooth planks, glue the sheet to the dark blue background",
                             "--seconds", sim_seconds, "-o", session},
                            dir / "simulate.log");
    int ws = 0;
    waitpid(pid, &ws, 0);
    if (!WIFEXITED(ws) || WEXITSTATUS(ws) != 0) {
      std::fprintf(stderr, "bench: articula simulate failed (see %s)\n", (dir / "simulate.log").c_str());
      return 1;
    }
  }

  std::fprintf(stderr, "bench: real time, %.0f s, subscriber attached, recording on%s\n", seconds,
               registration ? ", registration on" : "");
  Result rt;
  const std::string recording = (dir / "recording.mcap").string();
  std::vector<std::string> realtime = {"--source", "replay", "--replay", session, "--loop", "1", "--record", recording};
  if (registration)
    for (const char* a : {"--registration-reference", session.c_str(), "--registration-frame", "0"})
      realtime.push_back(a);
  if (!RunDaemon(articulad, realtime, seconds, dir, "realtime", &rt)) return 1;
  std::error_code ec;
  const double recording_mb = static_cast<double>(fs::file_size(recording, ec)) / 1e6;
  std::fprintf(stderr, "bench: lossless, %.0f s, subscriber attached\n", lossless_seconds);
  Result ll;
  if (!RunDaemon(articulad, {"--source", "replay", "--replay", session, "--loop", "1", "--lossless", "1", "--hwm", "64"},
                 lossless_seconds, dir, "lossless", &ll))
    return 1;

  const auto& s = rt.status;
  const uint64_t camera_dropped = s.frames_dropped_no_slot() + s.frames_dropped_queue_full();
  std::printf("{\n  \"realtime\": {\n");
  std::printf("    \"seconds\": %.1f, \"camera_frames\": %llu, \"camera_fps\": %.1f,\n", rt.wall_s,
              static_cast<unsigned long long>(s.frames()), static_cast<double>(s.frames()) / s.uptime_s());
  std::printf("    \"camera_frames_dropped\": %llu, \"groups_broken\": %llu, \"groups_behind\": %llu,\n",
              static_cast<unsigned long long>(camera_dropped), static_cast<unsigned long long>(s.groups_broken()),
              static_cast<unsigned long long>(s.groups_dropped_behind() + s.decode_skipped_behind() +
                                              s.decode_dropped_no_output()));
  std::printf("    \"frames_3d_out\": %llu, \"depth_published\": %llu, \"mesh_published\": %llu,\n",
              static_cast<unsigned long long>(s.frames_out()), static_cast<unsigned long long>(s.depth_published()),
              static_cast<unsigned long long>(s.mesh_published()));
  std::printf("    \"latency_p50_ms\": %.2f, \"latency_p99_ms\": %.2f, \"latency_max_ms\": %.2f,\n",
              s.latency_p50_ms(), s.latency_p99_ms(), s.latency_max_ms());
  std::printf("    \"cpu_cores\": %.2f, \"peak_memory_mb\": %.1f, \"exit_code\": %d,\n", rt.cpu_s / rt.wall_s,
              rt.peak_mb, rt.exit_code);
  std::printf("    \"camera_frames_at_stop\": %lld, \"recorded_frames_at_stop\": %lld, \"recording_dropped\": %llu, "
              "\"recording_mb\": %.1f,\n",
              rt.frames_at_stop, rt.recorded_at_stop, static_cast<unsigned long long>(s.recording_dropped()),
              recording_mb);
  std::printf("    \"subscriber\": {\"depth\": %llu, \"mesh\": %llu, \"depth_gaps\": %llu, \"mb_per_s\": %.1f},\n",
              static_cast<unsigned long long>(rt.sub_depth), static_cast<unsigned long long>(rt.sub_mesh),
              static_cast<unsigned long long>(rt.sub_gaps), rt.sub_mb_per_s);
  {
    // Mesh latency as the subscriber saw it, every mesh of the run: the
    // first second (40 3D frames) on its own, and the whole run with it.
    const std::vector<double>& m = rt.mesh_latency_ms;
    articula::daemon::LatencyWindow all(std::max<size_t>(1, m.size())), first(40);
    for (size_t k = 0; k < m.size(); ++k) {
      all.Add(m[k]);
      if (k < 40) first.Add(m[k]);
    }
    const articula::daemon::LatencySummary a = all.Summary();
    std::printf("    \"mesh_latency\": {\"meshes\": %zu, \"p50_ms\": %.2f, \"p99_ms\": %.2f, \"max_ms\": %.2f, "
                "\"first_second_max_ms\": %.2f, \"first_five_ms\": [",
                m.size(), a.p50_ms, a.p99_ms, a.max_ms, first.Summary().max_ms);
    for (size_t k = 0; k < 5 && k < m.size(); ++k) std::printf("%s%.1f", k ? ", " : "", m[k]);
    std::printf("]}%s\n", registration ? "," : "");
  }
  if (registration) {
    std::printf("    \"registration\": {\"frames_3d_out\": %llu, \"registered\": %llu, \"dropped_behind\": %llu, "
                "\"failed\": %llu, \"in_stage\": %u, \"reacquired\": %llu,\n",
                static_cast<unsigned long long>(s.frames_out()), static_cast<unsigned long long>(s.registered()),
                static_cast<unsigned long long>(s.registration_dropped_behind()),
                static_cast<unsigned long long>(s.registration_failed()), s.registration_in_stage(),
                static_cast<unsigned long long>(s.registration_reacquired()));
    std::printf("      \"registered_per_s\": %.1f, \"latency_p50_ms\": %.1f, \"latency_p99_ms\": %.1f, "
                "\"latency_max_ms\": %.1f, \"compute_p50_ms\": %.1f, \"compute_p99_ms\": %.1f,\n",
                static_cast<double>(s.registered()) / s.uptime_s(), s.registration_latency_p50_ms(),
                s.registration_latency_p99_ms(), s.registration_latency_max_ms(), s.registration_compute_p50_ms(),
                s.registration_compute_p99_ms());
    std::string error = s.registration_error();
    for (char& c : error)
      if (c == '"' || c == '\\' || static_cast<unsigned char>(c) < 0x20) c = '\'';  // still a JSON string
    std::printf("      \"published\": %llu, \"last_error\": \"%s\",\n",
                static_cast<unsigned long long>(s.registration_published()), error.c_str());
    std::printf("      \"subscriber\": {\"registration\": %llu, \"registration_gaps\": %llu, \"references\": %llu}}\n",
                static_cast<unsigned long long>(rt.sub_registration),
                static_cast<unsigned long long>(rt.sub_registration_gaps),
                static_cast<unsigned long long>(rt.sub_references));
  }
  std::printf("  },\n  \"lossless\": {\n");
  const auto& l = ll.status;
  std::printf("    \"seconds\": %.1f, \"frames_3d_out\": %llu, \"frames_3d_per_s\": %.1f, \"camera_frames_per_s\": %.1f,\n",
              ll.wall_s, static_cast<unsigned long long>(l.frames_out()),
              static_cast<double>(l.frames_out()) / l.uptime_s(), static_cast<double>(l.frames()) / l.uptime_s());
  std::printf("    \"groups_dropped\": %llu, \"cpu_cores\": %.2f, \"peak_memory_mb\": %.1f, \"exit_code\": %d,\n",
              static_cast<unsigned long long>(l.frames_dropped_no_slot() + l.frames_dropped_queue_full() +
                                              l.groups_dropped_behind() + l.decode_skipped_behind()),
              ll.cpu_s / ll.wall_s, ll.peak_mb, ll.exit_code);
  std::printf("    \"subscriber\": {\"depth\": %llu, \"mesh\": %llu, \"depth_gaps\": %llu}\n",
              static_cast<unsigned long long>(ll.sub_depth), static_cast<unsigned long long>(ll.sub_mesh),
              static_cast<unsigned long long>(ll.sub_gaps));
  std::printf("  },\n  \"session\": \"%s\"\n}\n", session.c_str());
  if (keep.empty()) fs::remove_all(dir);
  return 0;
}
