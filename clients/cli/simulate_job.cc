#include "clients/cli/simulate_job.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <memory>

#include "clients/cli/background_writer.h"
#include "clients/cli/ground_truth_writer.h"
#include "clients/cli/speech_script.h"
#include "pipeline/io/atomic_file.h"
#include "pipeline/io/session.h"
#include "pipeline/sim/rig_simulator.h"

namespace articula::cli {

namespace fs = std::filesystem;

namespace {
constexpr double kSentencePauseS = 0.4;
constexpr double kAudioBlockS = 0.1;
}  // namespace

Expected<SimulateSummary> RunSimulateJob(const SimulateJob& job) {
  if (job.truth_every < 1) return Status::Error("--truth-every must be >= 1");
  // Check everything the rig needs before the slow part.
  sim::RigSimulatorOptions options;
  options.codec.name = job.codec;
  options.motion_within_group = !job.static_groups;
  options.seed = job.seed;
  options.render.read_noise *= job.noise;
  options.render.shot_noise *= job.noise * job.noise;
  {
    const sim::HeadScript still(std::nullopt, sim::HeadMotionOptions(), 0);
    auto check = sim::RigSimulator::Create(options, &still);
    if (!check) return check.status();
  }
  std::unique_ptr<GroundTruthWriter> truth;
  if (!job.ground_truth_dir.empty()) {
    auto w = GroundTruthWriter::Create(job.ground_truth_dir);
    if (!w) return w.status();
    truth = std::move(*w);
  }
  const std::string& out = job.output;
  io::AtomicFile session_file(out);

  auto script = BuildSpeechScript(job.sentences, job.seconds, kSentencePauseS, [](int i, const std::string& s) {
    std::fprintf(stderr, "[simulate] festival: sentence %d: %s\n", i + 1, s.c_str());
  });
  if (!script) return script.status();
  const sim::HeadScript head_script(speech::Coarticulation(script->phones, speech::CoarticulationOptions()),
                                    sim::HeadMotionOptions(), job.seed);
  auto simulator = sim::RigSimulator::Create(options, &head_script);
  if (!simulator) return simulator.status();
  sim::RigSimulator& rig = **simulator;
  const int n = rig.pattern_count();
  const uint64_t groups = static_cast<uint64_t>(std::floor(script->duration_s * options.frame_rate_hz / n));
  if (groups == 0) return Status::Error("--seconds is shorter than one pattern group");
  const uint64_t frames = groups * static_cast<uint64_t>(n);

  const io::RigDescription description = rig.Description("virtual-rig");
  auto writer = io::SessionWriter::Create(session_file.temp_path(), description);
  if (!writer) return writer.status();
  for (const io::TranscriptEntry& e : script->transcript)
    if (Status s = (*writer)->WriteTranscript(e); !s) return s;

  // Compression and file writes overlap the rendering of the next frames.
  BackgroundWriter background(16);
  const int rate = script->audio.sample_rate_hz;
  const size_t block = static_cast<size_t>(std::llround(kAudioBlockS * rate));
  size_t audio_next = 0;
  // Writes the audio blocks that start at or before until_ns.
  const auto write_audio = [&](int64_t until_ns) -> Status {
    const std::vector<int16_t>& pcm = script->audio.samples;
    while (audio_next < pcm.size() && static_cast<int64_t>(audio_next) * 1000000000 / rate <= until_ns) {
      io::AudioBlock a;
      a.sample_rate_hz = rate;
      a.first_sample = audio_next;
      a.time_ns = static_cast<int64_t>(audio_next) * 1000000000 / rate;
      const size_t end = std::min(pcm.size(), audio_next + block);
      a.samples.assign(pcm.begin() + static_cast<std::ptrdiff_t>(audio_next), pcm.begin() + static_cast<std::ptrdiff_t>(end));
      if (Status s = background.Submit([&w = **writer, a = std::move(a)] { return w.WriteAudio(a); }); !s) return s;
      audio_next = end;
    }
    return Status::Ok();
  };
  const auto start = std::chrono::steady_clock::now();
  std::fprintf(stderr, "[simulate] %.2f s of speech: %llu camera frames, %llu 3D frames of %s (%d patterns)\n",
               script->duration_s, static_cast<unsigned long long>(frames), static_cast<unsigned long long>(groups),
               rig.codec().name.c_str(), n);
  CameraFrame frame;
  for (uint64_t i = 0; i < frames; ++i) {
    rig.RenderFrame(i, &frame);
    // Audio blocks up to this frame's time, in time order with the frames.
    if (Status s = write_audio(frame.sensor_time_ns); !s) return s;
    // The frame is copied: the renderer reuses its buffer for the next one.
    auto copy = std::make_shared<CameraFrame>(frame);
    copy->image = frame.image.clone();
    // In the order a host receives them: the projector is triggered by each
    // exposure (same counter, time and pattern), and by the time a frame is
    // delivered (its exposure over) the next frame's trigger has fired.
    std::vector<TriggerEvent> triggers;
    const auto trigger_of = [&](uint64_t k) {
      return TriggerEvent{k, rig.FrameTimeNs(k), static_cast<int>(k % static_cast<uint64_t>(n))};
    };
    if (i == 0) triggers.push_back(trigger_of(0));
    if (i + 1 < frames) triggers.push_back(trigger_of(i + 1));
    if (Status s = background.Submit([&w = **writer, triggers = std::move(triggers), copy] {
          for (const TriggerEvent& t : triggers)
            if (Status e = w.WriteTrigger(t); !e) return e;
          return w.WriteFrame(*copy);
        });
        !s)
      return s;
    // The tables get every 3D frame, the per-pixel arrays every Nth.
    if (truth && frame.pattern_index == n - 1) {
      auto t = std::make_shared<sim::GroupTruth>();
      rig.RenderTruth(i / n, t.get());
      const bool arrays = (i / n) % static_cast<uint64_t>(job.truth_every) == 0;
      if (Status s = background.Submit([&tw = *truth, &head = rig.head(), t, arrays] { return tw.Write(*t, head, arrays); });
          !s)
        return s;
    }
    const uint64_t done = i + 1;
    if (done % 200 == 0 || done == frames) {
      const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const double fps = done / std::max(elapsed, 1e-9);
      std::fprintf(stderr, "[simulate] %6.2f / %.2f s  %llu / %llu frames  %.1f frames/s  %.0f s left\n",
                   static_cast<double>(done) / options.frame_rate_hz, frames / options.frame_rate_hz,
                   static_cast<unsigned long long>(done), static_cast<unsigned long long>(frames), fps,
                   (frames - done) / fps);
    }
  }
  // Audio after the last frame.
  if (Status s = write_audio(std::numeric_limits<int64_t>::max()); !s) return s;
  if (Status s = background.Finish(); !s) return s;
  if (Status s = (*writer)->Close(); !s) return s;
  if (Status s = session_file.Commit(); !s) return s;
  if (truth) {
    if (Status s = truth->Commit(script->phones, out, rig.codec().name, n, options.frame_rate_hz); !s) {
      std::error_code ec;
      fs::remove(out, ec);
      return s;
    }
  }
  SimulateSummary summary;
  summary.seconds = frames / options.frame_rate_hz;
  summary.frames = frames;
  summary.groups = groups;
  summary.sentences = script->transcript.size();
  summary.phones = script->phones;
  summary.frames_per_s =
      frames / std::max(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 1e-9);
  return summary;
}

}  // namespace articula::cli
