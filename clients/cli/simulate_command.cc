// articula simulate: a recorded session from the virtual rig. Festival speaks
// the text, the coarticulation model moves the face, the rig films it at
// 200 Hz through the chosen codec's patterns; the session (frames, triggers,
// audio, transcript, rig) goes to one MCAP file and, on request, the ground
// truth of every 3D frame to a directory beside it.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "clients/cli/args.h"
#include "clients/cli/commands.h"
#include "clients/cli/ground_truth_writer.h"
#include "clients/cli/speech_script.h"
#include "drivers/sim/sim_frame_source.h"
#include "pipeline/io/atomic_file.h"
#include "pipeline/io/session.h"
#include "pipeline/sim/rig_simulator.h"

namespace articula::cli {

namespace fs = std::filesystem;

namespace {

constexpr const char* kDefaultCorpus = "../shared/data/speech/harvard.txt";
constexpr double kSentencePauseS = 0.4;
constexpr double kAudioBlockS = 0.1;

constexpr const char* kHelp =
    "usage: articula simulate (--text \"...\" | --sentences FILE) [--seconds S] [--seed N] [--noise SCALE]\n"
    "                         [--codec NAME] [--static-groups] [--ground-truth DIR] -o SESSION.mcap\n\n"
    "  --text \"...\"          what the face says (spoken by Festival)\n"
    "  --sentences FILE      one sentence per line, spoken in order with 0.4 s pauses\n"
    "                        (default: ../shared/data/speech/harvard.txt)\n"
    "  --seconds S           session length (default: all of --text; 10 s of a sentence file)\n"
    "  --seed N              camera noise, head sway and blinks (default 1); same seed, same bytes\n"
    "  --noise SCALE         camera noise relative to the default sensor (read 0.5 levels, shot 1/60\n"
    "                        level^2 per level); 0 renders noise-free frames (default 1)\n"
    "  --codec NAME          ps3+2 (default), ps2x3, ps3, gray\n"
    "  --static-groups       hold the head still during each pattern group (the motion-free control)\n"
    "  --ground-truth DIR    per 3D frame: true depth (.pcd), surface coordinates and labels (.npy);\n"
    "                        markers, articulation, head pose and phones (.csv); DIR/truth.json\n"
    "  -o SESSION.mcap       the session file\n";

int Fail(const std::string& message) {
  std::fprintf(stderr, "articula simulate: error: %s\n", message.c_str());
  return 2;
}

}  // namespace

int SimulateCommand(int argc, char** argv) {
  auto args = ParseArgs(argc, argv, 1,
                        {"--text", "--sentences", "--seconds", "--seed", "--noise", "--codec", "--ground-truth", "-o"},
                        {"--help", "-h", "--static-groups"}, {});
  if (!args) return Fail(args.message() + " (see articula simulate --help)");
  if (args->Has("--help") || args->Has("-h")) {
    std::fputs(kHelp, stdout);
    return 0;
  }
  if (!args->positional.empty()) return Fail("unexpected argument '" + args->positional[0] + "'");
  if (!args->Has("-o")) return Fail("missing -o SESSION.mcap");
  if (args->Has("--text") && args->Has("--sentences")) return Fail("give --text or --sentences, not both");
  const std::string out = args->Get("-o");
  auto seconds = args->GetDouble("--seconds", args->Has("--text") ? 0.0 : 10.0);
  auto seed = args->GetInt("--seed", 1);
  auto noise = args->GetDouble("--noise", 1.0);
  if (!seconds) return Fail(seconds.message());
  if (!seed) return Fail(seed.message());
  if (!noise) return Fail(noise.message());
  if (args->Has("--seconds") && !(*seconds > 0 && *seconds <= 3600)) return Fail("--seconds must be in (0, 3600]");
  if (*seed < 0) return Fail("--seed must be >= 0");
  if (!(*noise >= 0 && *noise <= 100)) return Fail("--noise must be in [0, 100]");

  std::vector<std::string> sentences;
  if (args->Has("--text")) {
    sentences = {args->Get("--text")};
  } else {
    const std::string file = args->Get("--sentences", kDefaultCorpus);
    if (!args->Has("--sentences") && !fs::exists(file))
      return Fail(std::string("no --text or --sentences given and the default corpus ") + kDefaultCorpus +
                  " is not there (run from the repository beside ../shared, or pass one)");
    auto read = ReadSentences(file);
    if (!read) return Fail(read.message());
    sentences = std::move(*read);
  }

  // Check everything the rig needs before the slow part.
  sim::RigSimulatorOptions options;
  options.codec.name = args->Get("--codec", "ps3+2");
  options.motion_within_group = !args->Has("--static-groups");
  options.seed = static_cast<uint64_t>(*seed);
  options.render.read_noise *= *noise;
  options.render.shot_noise *= *noise * *noise;
  {
    const sim::Performance still(std::nullopt, sim::HeadMotionOptions(), 0);
    auto check = sim::RigSimulator::Create(options, &still);
    if (!check) return Fail(check.message());
  }
  std::unique_ptr<GroundTruthWriter> truth;
  if (args->Has("--ground-truth")) {
    auto w = GroundTruthWriter::Create(args->Get("--ground-truth"));
    if (!w) return Fail(w.message());
    truth = std::move(*w);
  }
  io::AtomicFile session_file(out);

  auto script = BuildSpeechScript(sentences, *seconds, kSentencePauseS, [](int i, const std::string& s) {
    std::fprintf(stderr, "[simulate] festival: sentence %d: %s\n", i + 1, s.c_str());
  });
  if (!script) return Fail(script.message());
  const sim::Performance performance(speech::Coarticulation(script->phones, speech::CoarticulationOptions()),
                                     sim::HeadMotionOptions(), static_cast<uint64_t>(*seed));
  auto simulator = sim::RigSimulator::Create(options, &performance);
  if (!simulator) return Fail(simulator.message());
  sim::RigSimulator& rig = **simulator;
  const int n = rig.pattern_count();
  const uint64_t groups = static_cast<uint64_t>(std::floor(script->duration_s * options.frame_rate_hz / n));
  if (groups == 0) return Fail("--seconds is shorter than one pattern group");
  const uint64_t frames = groups * static_cast<uint64_t>(n);

  io::RigDescription description;
  description.rig_id = "virtual-rig";
  description.calibration = rig.calibration();
  description.codec = rig.codec();
  auto writer = io::SessionWriter::Create(session_file.temp_path(), description);
  if (!writer) return Fail(writer.message());
  for (const io::TranscriptEntry& e : script->transcript)
    if (Status s = (*writer)->WriteTranscript(e); !s) return Fail(s.message());

  drivers::SimFrameSource source(&rig, {frames, false});
  const int rate = script->audio.sample_rate_hz;
  const size_t block = static_cast<size_t>(std::llround(kAudioBlockS * rate));
  size_t audio_next = 0;
  const auto start = std::chrono::steady_clock::now();
  std::fprintf(stderr, "[simulate] %.2f s of speech: %llu camera frames, %llu 3D frames of %s (%d patterns)\n",
               script->duration_s, static_cast<unsigned long long>(frames), static_cast<unsigned long long>(groups),
               rig.codec().name.c_str(), n);
  CameraFrame frame;
  for (uint64_t i = 0; i < frames; ++i) {
    if (Status s = source.Next(&frame); !s) return Fail(s.message());
    // Audio blocks up to this frame's time, in time order with the frames.
    while (audio_next < script->audio.samples.size() &&
           static_cast<int64_t>(audio_next) * 1000000000 / rate <= frame.sensor_time_ns) {
      io::AudioBlock a;
      a.sample_rate_hz = rate;
      a.first_sample = audio_next;
      a.time_ns = static_cast<int64_t>(audio_next) * 1000000000 / rate;
      const size_t end = std::min(script->audio.samples.size(), audio_next + block);
      a.samples.assign(script->audio.samples.begin() + audio_next, script->audio.samples.begin() + end);
      if (Status s = (*writer)->WriteAudio(a); !s) return Fail(s.message());
      audio_next = end;
    }
    if (Status s = (*writer)->WriteTrigger(source.last_trigger()); !s) return Fail(s.message());
    if (Status s = (*writer)->WriteFrame(frame); !s) return Fail(s.message());
    if (truth && frame.pattern_index == n - 1) {
      sim::GroupTruth t;
      rig.RenderTruth(i / n, &t);
      if (Status s = truth->Write(t, rig.head()); !s) return Fail(s.message());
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
  while (audio_next < script->audio.samples.size()) {
    io::AudioBlock a;
    a.sample_rate_hz = rate;
    a.first_sample = audio_next;
    a.time_ns = static_cast<int64_t>(audio_next) * 1000000000 / rate;
    const size_t end = std::min(script->audio.samples.size(), audio_next + block);
    a.samples.assign(script->audio.samples.begin() + audio_next, script->audio.samples.begin() + end);
    if (Status s = (*writer)->WriteAudio(a); !s) return Fail(s.message());
    audio_next = end;
  }
  if (Status s = (*writer)->Close(); !s) return Fail(s.message());
  if (Status s = session_file.Commit(); !s) return Fail(s.message());
  if (truth) {
    if (Status s = truth->Commit(script->phones, out, rig.codec().name, n, options.frame_rate_hz); !s) {
      std::error_code ec;
      fs::remove(out, ec);
      return Fail(s.message());
    }
  }
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("wrote %s: %.2f s, %llu camera frames (%llu 3D frames of %s), %zu sentences, %.1f MB; "
              "rendered at %.1f frames/s\n",
              out.c_str(), frames / options.frame_rate_hz, static_cast<unsigned long long>(frames),
              static_cast<unsigned long long>(groups), rig.codec().name.c_str(), script->transcript.size(),
              fs::file_size(out) / 1e6, frames / std::max(elapsed, 1e-9));
  if (truth) std::printf("ground truth in %s (truth.json describes the files)\n", args->Get("--ground-truth").c_str());
  return 0;
}

}  // namespace articula::cli
