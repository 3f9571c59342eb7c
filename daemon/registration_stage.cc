#include "daemon/registration_stage.h"

#include "daemon/clock.h"
#include "daemon/newest_wins.h"

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <latch>

namespace articula::daemon {

namespace {

// How long the stage's thread sleeps when nothing waits: small next to the
// 25 ms between 3D frames, and no busy loop on a 2-core machine.
constexpr auto kIdle = std::chrono::microseconds(500);

// Into the slot's buffers (allocated at construction): no allocation while
// the daemon runs.
void CopyInto(const DepthField& from, DepthField* to) {
  from.points_mm.copyTo(to->points_mm);
  from.texture.copyTo(to->texture);
  from.valid.copyTo(to->valid);
  from.proj_column.copyTo(to->proj_column);
  from.quality.copyTo(to->quality);
}

}  // namespace

bool RegistrationStageOptions::IsValid(std::string* error) const {
  if (nice < 0 || nice > 19) {
    *error = "registration stage: nice must be 0..19 (lowering priority needs no privilege), got " +
             std::to_string(nice);
    return false;
  }
  if (slots < 2 || slots > 16) {
    *error = "registration stage: slots must be 2..16 (one registering, one waiting at least), got " +
             std::to_string(slots);
    return false;
  }
  return registration.IsValid(error);
}

Expected<std::unique_ptr<RegistrationStage>> RegistrationStage::Create(reg::ReferenceFace reference,
                                                                       const RegistrationStageOptions& options,
                                                                       cv::Size size, RegistrationSink sink) {
  std::string error;
  if (!options.IsValid(&error)) return Status::Error(error);
  if (size.width <= 0 || size.height <= 0) return Status::Error("registration stage: no camera size");
  return std::unique_ptr<RegistrationStage>(new RegistrationStage(std::move(reference), options, size, std::move(sink)));
}

RegistrationStage::RegistrationStage(reg::ReferenceFace reference, const RegistrationStageOptions& options,
                                     cv::Size size, RegistrationSink sink)
    : reference_(std::move(reference)),
      options_(options),
      sink_(std::move(sink)),
      jobs_(options.slots,
            [size](Job& j) {
              j.depth.points_mm.create(size);
              j.depth.texture.create(size);
              j.depth.valid.create(size);
              j.depth.proj_column.create(size);
              j.depth.quality.create(size);
            }),
      // Holds every slot, so a push after an acquire never fails.
      waiting_(static_cast<size_t>(options.slots)),
      registrar_(reference_, options_.registration) {
}

void RegistrationStage::WarmUp() {
  // The reference registered to itself, on the stage's thread: the
  // result's buffers allocated, the reference's pages in, the thread's TBB
  // arena started, all before the first live frame. The registrar is not
  // kept: the first live frame finds its markers afresh.
  reg::Registrar warm(reference_, options_.registration, reg::ReferenceMarkers(reference_));
  (void)warm.Register(reference_.depth, &result_);
}

RegistrationStage::~RegistrationStage() { Finish(); }

void RegistrationStage::Start() {
  if (started_) return;
  started_ = true;
  std::latch warm(1);
  thread_ = std::thread([this, &warm] {
    WarmUp();
    warm.count_down();
    Run();
  });
  warm.wait();
}

void RegistrationStage::Offer(const DepthItem& item) {
  offered_.fetch_add(1, std::memory_order_relaxed);
  int slot = jobs_.TryAcquire();
  while (slot < 0 && options_.lossless) {
    std::this_thread::sleep_for(kIdle);
    slot = jobs_.TryAcquire();
  }
  if (slot < 0) {
    dropped_behind_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  Job& job = jobs_.item(slot);
  CopyInto(item.depth, &job.depth);
  job.id = item.id;
  job.last_host_time_ns = item.last_host_time_ns;
  waiting_.TryPush(slot);
}

void RegistrationStage::Finish() {
  if (!started_ || joined_) return;
  finishing_ = true;
  thread_.join();
  joined_ = true;
}

void RegistrationStage::Run() {
  // Best effort: if the nice value cannot be set (a seccomp filter, say),
  // registration still runs, at the pipeline's priority; the log says so.
  if (options_.nice > 0 && setpriority(PRIO_PROCESS, static_cast<id_t>(gettid()), options_.nice) != 0)
    std::fprintf(stderr, "articulad: registration: running at normal priority (setpriority: %s)\n",
                 std::strerror(errno));
  for (;;) {
    if (Step()) continue;
    if (finishing_.load() && waiting_.size() == 0) break;
    std::this_thread::sleep_for(kIdle);
  }
}

bool RegistrationStage::Step() {
  int slot = -1;
  if (options_.lossless) {
    if (!waiting_.TryPop(&slot)) return false;
  } else if (!TakeNewest(&waiting_, &slot, [this](int stale) {  // what waited behind a slow registration
               jobs_.Release(stale);
               dropped_behind_.fetch_add(1, std::memory_order_relaxed);
             })) {
    return false;
  }
  const Job& job = jobs_.item(slot);
  const auto t0 = std::chrono::steady_clock::now();
  const Status s = registrar_.Register(job.depth, &result_);
  reacquired_.store(registrar_.reacquired(), std::memory_order_relaxed);
  const double compute_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  const RegisteredItem out{&result_, job.id, job.last_host_time_ns};
  // The copy is no longer needed (Register copied what it changes): free
  // the slot before publishing.
  jobs_.Release(slot);
  if (!s) {
    Fail(s);
    return true;
  }
  if (sink_) sink_(out);
  const double latency_ms = static_cast<double>(NowNs() - out.last_frame_arrival_ns) * 1e-6;
  registered_.fetch_add(1, std::memory_order_relaxed);
  latency_.Add(latency_ms);
  compute_.Add(compute_ms);
  return true;
}

void RegistrationStage::Fail(const Status& s) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    last_error_ = s.message();
  }
  failed_.fetch_add(1, std::memory_order_relaxed);
}

RegistrationStatus RegistrationStage::status() const {
  RegistrationStatus r;
  // The outcomes before the offers: offered only grows, so in_stage >= 0.
  r.registered = registered_.load();
  r.dropped_behind = dropped_behind_.load();
  r.failed = failed_.load();
  r.reacquired = reacquired_.load();
  r.offered = offered_.load();
  const uint64_t done = r.registered + r.dropped_behind + r.failed;
  r.in_stage = r.offered > done ? r.offered - done : 0;
  {
    std::lock_guard<std::mutex> lock(mu_);
    r.last_error = last_error_;
  }
  const LatencySummary latency = latency_.Summary(), compute = compute_.Summary();
  r.latency_p50_ms = latency.p50_ms;
  r.latency_p99_ms = latency.p99_ms;
  r.latency_max_ms = latency.max_ms;
  r.compute_p50_ms = compute.p50_ms;
  r.compute_p99_ms = compute.p99_ms;
  return r;
}

}  // namespace articula::daemon
