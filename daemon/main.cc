// articulad: the capture-and-process daemon. This step runs the dataflow on
// the virtual rig and publishes depth fields; see daemon/config.h.
//
//   articulad [--config FILE] [--check-config] [flags]
//
// Logs to stderr, one line per event, "articulad: " first (journald adds
// the time). SIGTERM or SIGINT: capture stops, what is in flight goes out,
// exit 0. Exit 2: a bad config or flag, or a socket that cannot be bound.
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include "daemon/config.h"
#include "daemon/dataflow.h"
#include "daemon/publisher.h"
#include "drivers/sim/sim_frame_source.h"
#include "pipeline/sim/performance.h"
#include "pipeline/sim/rig_simulator.h"

namespace {

std::atomic<int> g_signal{0};
void OnSignal(int s) { g_signal = s; }

int Fail(const std::string& message) {
  std::fprintf(stderr, "articulad: %s\n", message.c_str());
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace articula;
  std::string config_path;
  bool check_only = false;
  std::vector<std::string> flags;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--config" && i + 1 < argc) {
      config_path = argv[++i];
    } else if (a == "--check-config") {
      check_only = true;
    } else if (a == "--help" || a == "-h") {
      std::printf("usage: articulad [--config FILE] [--check-config] [--source sim] [--seconds S] [--seed N]\n"
                  "                 [--codec NAME] [--publish ENDPOINT] [--hwm N] [--texture 0|1] [--lossless 0|1]\n"
                  "                 [--rig-id NAME] [--status-interval S]\n");
      return 0;
    } else {
      flags.push_back(a);
    }
  }
  daemon::Config config;
  if (!config_path.empty()) {
    auto c = daemon::ReadConfig(config_path);
    if (!c) return Fail(c.message());
    config = *c;
  }
  if (Status s = daemon::ApplyFlags(flags, &config); !s) return Fail(s.message());
  if (Status s = daemon::Validate(config); !s) return Fail("config: " + s.message());

  // The virtual rig: the head sways and blinks (no speech yet).
  const sim::Performance performance(std::nullopt, sim::HeadMotionOptions(), static_cast<uint64_t>(config.sim_seed));
  sim::RigSimulatorOptions rig_options;
  rig_options.codec.name = config.codec;
  rig_options.seed = static_cast<uint64_t>(config.sim_seed);
  auto rig = sim::RigSimulator::Create(rig_options, &performance);
  if (!rig) return Fail("config: " + rig.message());
  if (check_only) {
    std::printf("articulad: config is valid\n");
    return 0;
  }
  const uint64_t frames = config.sim_seconds > 0
                              ? static_cast<uint64_t>(config.sim_seconds * rig_options.frame_rate_hz)
                              : UINT64_MAX;
  drivers::SimFrameSource source(rig->get(), {frames, !config.lossless});

  daemon::PublisherOptions publish;
  publish.endpoint = config.publish_endpoint;
  publish.send_hwm = config.publish_hwm;
  publish.texture = config.publish_texture;
  publish.rig_id = config.rig_id;
  auto publisher = daemon::Publisher::Create(publish, (*rig)->calibration());
  if (!publisher) return Fail(publisher.message());

  daemon::DataflowOptions flow_options;
  flow_options.lossless = config.lossless;
  const int n = (*rig)->pattern_count();
  std::atomic<uint64_t> publish_errors{0};
  auto flow = daemon::Dataflow::Create(
      (*rig)->calibration(), (*rig)->codec(), &source,
      [&](const daemon::DepthItem& item, const daemon::OutputTiming&) {
        if (Status s = (*publisher)->PublishDepth(item, item.first_sequence / static_cast<uint64_t>(n)); !s) {
          if (publish_errors.fetch_add(1) == 0) std::fprintf(stderr, "articulad: %s\n", s.message().c_str());
        }
      },
      flow_options);
  if (!flow) return Fail(flow.message());

  std::signal(SIGTERM, OnSignal);
  std::signal(SIGINT, OnSignal);
  std::fprintf(stderr, "articulad: publishing depth on %s; source %s (%s, %d patterns)\n",
               (*publisher)->endpoint().c_str(), config.source.c_str(), config.codec.c_str(), n);
  (*flow)->Start();
  std::atomic<bool> done{false};
  Status end = Status::Ok();
  std::thread waiter([&] {
    end = (*flow)->Wait();
    done = true;
  });
  auto next_status = std::chrono::steady_clock::now();
  bool stopping = false;
  while (!done.load()) {
    if (g_signal.load() != 0 && !stopping) {
      std::fprintf(stderr, "articulad: signal %d: stopping\n", g_signal.load());
      (*flow)->Stop();
      stopping = true;
    }
    if (std::chrono::steady_clock::now() >= next_status) {
      const daemon::DataflowStatus s = (*flow)->status();
      std::fprintf(stderr,
                   "articulad: status: %llu frames, %llu 3D frames out; dropped %llu frames (no slot), %llu (queue), "
                   "%llu groups broken, %llu behind; latency p50 %.1f ms p99 %.1f ms\n",
                   static_cast<unsigned long long>(s.frames), static_cast<unsigned long long>(s.out),
                   static_cast<unsigned long long>(s.frames_dropped_no_slot),
                   static_cast<unsigned long long>(s.frames_dropped_queue_full),
                   static_cast<unsigned long long>(s.groups_broken),
                   static_cast<unsigned long long>(s.groups_dropped_behind + s.decode_skipped_behind), s.latency_p50_ms,
                   s.latency_p99_ms);
      next_status += std::chrono::duration_cast<std::chrono::steady_clock::duration>(
          std::chrono::duration<double>(config.status_interval_s));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  waiter.join();
  const daemon::DataflowStatus s = (*flow)->status();
  std::fprintf(stderr, "articulad: stopped: %llu frames, %llu 3D frames published%s%s\n",
               static_cast<unsigned long long>(s.frames), static_cast<unsigned long long>((*publisher)->published()),
               stopping ? "" : "; the source ended: ", stopping ? "" : end.message().c_str());
  return publish_errors.load() == 0 ? 0 : 1;
}
