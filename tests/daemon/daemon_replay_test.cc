// articulad (the Daemon class, in-process, with its real sockets on ipc
// endpoints) replaying recorded sessions of the virtual rig, losslessly,
// to a real subscriber:
//  - a session with injected faults (a start in mid-cycle, a dropped camera
//    frame, a duplicated trigger, a conflicting trigger, a late trigger, a
//    trigger with the wrong pattern, a timestamp jump): exactly the 3D
//    frames the faults break are missing, counted by cause, and every 3D
//    frame that arrives equals the offline reconstruction of the clean
//    session at its index (so no group mixed two projector cycles), for each
//    way of taking pattern indices (triggers, timestamps, frame tags);
//  - recording while replaying as fast as the pipeline goes: the recording
//    holds every frame and trigger of the source, byte for byte;
//  - the control socket: malformed requests and one of 100 KiB (over the
//    64 KiB limit) get errors, a recording to a path that cannot be written
//    is refused naming it, and the daemon goes on answering and publishing.
#include <chrono>
#include <filesystem>
#include <map>
#include <set>
#include <thread>

#include <gtest/gtest.h>
#include <zmq.h>

#include "clients/stream/control_client.h"
#include "clients/stream/depth_stream.h"
#include "daemon/daemon.h"
#include "drivers/sim/sim_frame_source.h"
#include "pipeline/codec/codec_factory.h"
#include "pipeline/io/depth_encoding.h"
#include "pipeline/io/session.h"
#include "pipeline/reconstruct/session_depth.h"
#include "pipeline/reconstruct/session_speech.h"
#include "pipeline/sim/head_script.h"
#include "pipeline/sim/rig_simulator.h"
#include "pipeline/triangulate/triangulator.h"
#include "tests/support/cli_runner.h"
#include "tests/support/test_data.h"

namespace articula::daemon {
namespace {

namespace fs = std::filesystem;

constexpr int kGroups = 30;
constexpr int kPatterns = 5;  // ps3+2

// The clean session: 30 3D frames of the virtual rig, its frames, triggers
// and the offline reconstruction of each group.
struct Clean {
  io::RigDescription rig;
  std::vector<CameraFrame> frames;
  std::vector<TriggerEvent> triggers;
  std::vector<DepthField> reference;  // by 3D frame index
};

const Clean& CleanSession() {
  static const Clean* clean = [] {
    auto* c = new Clean();
    static const sim::HeadScript still(std::nullopt, sim::HeadMotionOptions(), 3);
    sim::RigSimulatorOptions o;
    o.seed = 3;
    auto rig = sim::RigSimulator::Create(o, &still);
    EXPECT_TRUE(rig) << rig.message();
    drivers::SimFrameSource source(rig->get(), {kGroups * kPatterns, false});
    // The stream began at sequence 0: a recording of it keeps that origin
    // however late it starts (3D frame k is sequences 5k..5k+4).
    c->rig = (*rig)->Description("replay-faults");
    CameraFrame f;
    while (source.Next(&f)) {
      CameraFrame copy = f;
      copy.image = f.image.clone();
      c->frames.push_back(copy);
      TriggerEvent t[4];
      for (int n = source.TakeTriggers(t, 4), k = 0; k < n; ++k) c->triggers.push_back(t[k]);
    }
    EXPECT_EQ(c->triggers.size(), c->frames.size());
    for (size_t i = 0; i < c->triggers.size(); ++i) EXPECT_EQ(c->triggers[i].sequence, i);
    auto codec = codec::CreateCodec(c->rig.codec);
    auto tri = Triangulator::Create(c->rig.calibration);
    for (int g = 0; g < kGroups; ++g) {
      std::vector<cv::Mat> images;
      for (int k = 0; k < kPatterns; ++k) images.push_back(c->frames[static_cast<size_t>(g * kPatterns + k)].image);
      codec::DecodedGroup decoded;
      DepthField depth;
      EXPECT_TRUE((*codec)->Decode(images, &decoded));
      EXPECT_TRUE(tri->Triangulate(&decoded, &depth));
      c->reference.push_back(depth);
    }
    return c;
  }();
  return *clean;
}

// The faults, each in its own 3D frame (frame sequence numbers):
constexpr uint64_t kMidCycleStart = 3;  // frames 0-2 never recorded: 3D frame 0 broken
constexpr uint64_t kDroppedFrame = 52;  // 3D frame 10: the camera lost a frame (its trigger stays)
constexpr uint64_t kDuplicateTrigger = 60;   // 3D frame 12: delivered twice; nothing lost
constexpr uint64_t kConflictingTrigger = 77;  // 3D frame 15: a second trigger, another pattern, same time
constexpr uint64_t kLateTrigger = 88;        // 3D frame 17: trigger 2 ms late (tolerance 1.25 ms)
constexpr uint64_t kTimestampJump = 101;     // 3D frame 20: the sensor clock jumps 2 ms for one frame
constexpr uint64_t kGlitchedTrigger = 112;   // 3D frame 22: the trigger reports the wrong pattern
constexpr uint64_t kStalledTrigger = 70;     // 3D frame 14: triggers 70 and 71 reach the host with frame 72

struct Faults {
  bool inject = true;          // the faults above (else a clean recording from kMidCycleStart on)
  bool scramble_tags = false;  // frame tags that say nothing (a camera without pattern tags)
};

std::string WriteFaultySession(const fs::path& dir, const Faults& faults = {}, const std::string& name = "faulty.mcap") {
  const Clean& c = CleanSession();
  const std::string path = (dir / name).string();
  auto w = io::SessionWriter::Create(path, c.rig);
  EXPECT_TRUE(w) << w.message();
  EXPECT_TRUE((*w)->WriteTranscript({"the birch canoe", 0, 700'000'000}));
  int64_t next_audio = 0;
  for (uint64_t i = kMidCycleStart; i < c.frames.size(); ++i) {
    CameraFrame f = c.frames[i];
    // 16 kHz audio in 0.1 s blocks, in time order with the frames.
    for (; next_audio <= f.sensor_time_ns; next_audio += 100'000'000) {
      io::AudioBlock a;
      a.sample_rate_hz = 16000;
      a.first_sample = static_cast<uint64_t>(next_audio / 62'500);
      a.time_ns = next_audio;
      for (int k = 0; k < 1600; ++k) a.samples.push_back(static_cast<int16_t>((a.first_sample + k) * 7));
      EXPECT_TRUE((*w)->WriteAudio(a));
    }
    if (faults.scramble_tags) f.pattern_index = static_cast<int>((i * 3 + 1) % kPatterns);
    if (!faults.inject) {
      EXPECT_TRUE((*w)->WriteTrigger(c.triggers[i]));
      EXPECT_TRUE((*w)->WriteFrame(f));
      continue;
    }
    TriggerEvent t = c.triggers[i];
    if (i == kLateTrigger) t.time_ns += 2'000'000;
    if (i == kGlitchedTrigger) t.pattern_index = (t.pattern_index + 1) % kPatterns;
    if (i == kTimestampJump) f.sensor_time_ns += 2'000'000;
    if (i == kStalledTrigger + 2) {
      EXPECT_TRUE((*w)->WriteTrigger(c.triggers[kStalledTrigger]));
      EXPECT_TRUE((*w)->WriteTrigger(c.triggers[kStalledTrigger + 1]));
    }
    if (i != kStalledTrigger && i != kStalledTrigger + 1) {
      EXPECT_TRUE((*w)->WriteTrigger(t));
    }
    if (i == kDuplicateTrigger) {
      EXPECT_TRUE((*w)->WriteTrigger(t));
    }
    if (i == kConflictingTrigger) {
      TriggerEvent other = t;
      other.pattern_index = (t.pattern_index + 2) % kPatterns;
      EXPECT_TRUE((*w)->WriteTrigger(other));
    }
    if (i != kDroppedFrame) {
      EXPECT_TRUE((*w)->WriteFrame(f));
    }
  }
  EXPECT_TRUE((*w)->Close());
  return path;
}

// Runs the daemon on the caller's config until its source ends, with one
// subscriber collecting every depth field; `during` runs on the test thread
// while the daemon runs (control requests).
struct DaemonRun {
  std::map<uint64_t, DepthField> fields;  // by 3D frame index
  std::map<uint64_t, std::string> payloads;  // the depth payload on the wire, by 3D frame index
  std::map<uint64_t, uint64_t> first_sequences;  // each header's
  std::vector<uint64_t> order;
  uint64_t publish_gaps = 0;
  proto::DaemonStatus status;
};

DaemonRun RunDaemon(Config config, const std::function<void(Daemon&)>& during = {}) {
  DaemonRun run;
  config.wait_subscribers = 1;
  config.publish_hwm = 100000;  // lossless to this subscriber: nothing dropped on the way
  auto d = Daemon::Create(config);
  EXPECT_TRUE(d) << d.message();
  if (!d) return run;
  void* ctx = zmq_ctx_new();
  void* sub = zmq_socket(ctx, ZMQ_SUB);
  zmq_setsockopt(sub, ZMQ_SUBSCRIBE, "depth", 5);
  zmq_connect(sub, config.publish_endpoint.c_str());
  (*d)->Start();
  std::atomic<bool> stop{false};
  std::thread main_loop([&] {
    while (!stop.load() && !(*d)->finished()) (*d)->Tick(5);
  });
  if (during) during(**d);
  uint64_t last = 0;
  bool any = false;
  for (;;) {
    const auto parts = stream::ReceiveMessage(sub, (*d)->finished() ? 500 : 20000);
    if (parts.empty()) break;
    proto::DepthFieldHeader h;
    DepthField depth;
    const Status s = stream::DecodeDepthMessage(parts, &h, &depth);
    EXPECT_TRUE(s) << s.message();
    if (any && h.publish_sequence() != last + 1) ++run.publish_gaps;
    any = true;
    last = h.publish_sequence();
    run.order.push_back(h.frame_index());
    run.fields[h.frame_index()] = depth;
    run.payloads[h.frame_index()] = parts[2];
    run.first_sequences[h.frame_index()] = h.first_sequence();
  }
  stop = true;
  main_loop.join();
  run.status = (*d)->Report();
  const Status end = (*d)->Shutdown();
  EXPECT_NE(end.message().find("end of"), std::string::npos) << end.message();
  const int linger = 0;
  zmq_setsockopt(sub, ZMQ_LINGER, &linger, sizeof linger);
  zmq_close(sub);
  zmq_ctx_term(ctx);
  return run;
}

Config ReplayConfig(const fs::path& dir, const std::string& session) {
  Config c;
  c.source = "replay";
  c.replay_path = session;
  c.lossless = true;
  c.publish_mesh = false;
  c.publish_endpoint = "ipc://" + (dir / "pub").string();
  c.control_endpoint = "ipc://" + (dir / "ctl").string();
  c.status_interval_s = 0.2;
  c.log_interval_s = 60;
  c.record_dir = dir.string();  // control requests record in the test's directory
  return c;
}

// Every field that arrived is the clean reconstruction of its index: same
// valid pixels, depth within half the wire's 0.02 mm unit (plus float
// rounding of the points).
void ExpectAllMatchClean(const DaemonRun& run) {
  const Clean& c = CleanSession();
  for (const auto& [index, depth] : run.fields) {
    ASSERT_LT(index, c.reference.size());
    const DepthField& ref = c.reference[index];
    int mismatched = 0, valid = 0;
    double worst = 0;
    for (int y = 0; y < ref.height(); ++y)
      for (int x = 0; x < ref.width(); ++x) {
        const bool a = ref.valid(y, x) != 0, b = depth.valid(y, x) != 0;
        if (a != b) ++mismatched;
        if (!a || !b) continue;
        ++valid;
        worst = std::max(worst, static_cast<double>(std::abs(ref.points_mm(y, x)[2] - depth.points_mm(y, x)[2])));
      }
    EXPECT_EQ(mismatched, 0) << "3D frame " << index;
    EXPECT_GT(valid, 50000) << "3D frame " << index;
    EXPECT_LE(worst, 0.0101) << "3D frame " << index;
  }
  for (size_t k = 1; k < run.order.size(); ++k) EXPECT_LT(run.order[k - 1], run.order[k]) << "out of order";
  EXPECT_EQ(run.publish_gaps, 0u);
}

std::set<uint64_t> Indices(const DaemonRun& run) {
  std::set<uint64_t> s;
  for (const auto& [index, depth] : run.fields) s.insert(index);
  return s;
}

std::set<uint64_t> AllBut(std::set<uint64_t> lost) {
  std::set<uint64_t> s;
  for (uint64_t i = 0; i < kGroups; ++i)
    if (!lost.count(i)) s.insert(i);
  return s;
}

TEST(DaemonReplay, TriggerSyncDiscardsExactlyTheGroupsFaultsBreak) {
  const fs::path dir = testing::TempDir("daemon_faults_trigger");
  const DaemonRun run = RunDaemon(ReplayConfig(dir, WriteFaultySession(dir)));
  EXPECT_EQ(Indices(run), AllBut({0, 10, 15, 17, 20, 22}));
  ExpectAllMatchClean(run);
  const proto::DaemonStatus& s = run.status;
  EXPECT_EQ(s.pattern_sync(), "trigger");
  EXPECT_EQ(s.frames(), kGroups * kPatterns - 3 - 1);
  EXPECT_EQ(s.triggers(), kGroups * kPatterns - 3 + 2);  // one duplicate, one conflicting
  EXPECT_EQ(s.duplicate_triggers(), 1u);
  EXPECT_GE(s.trigger_glitches(), 1u);
  EXPECT_EQ(s.sequence_gaps(), 1u);
  // Frames without a pattern: frame 77 (ambiguous), 88 (no trigger in
  // time), 101 (its time moved off its trigger), 112 (glitched trigger).
  EXPECT_EQ(s.frames_without_pattern(), 4u);
  EXPECT_EQ(s.groups(), 24u);
  EXPECT_EQ(s.frames_dropped_no_slot() + s.frames_dropped_queue_full() + s.decode_skipped_behind(), 0u);
}

TEST(DaemonReplay, TimestampSyncIgnoresTriggersAndCatchesTheJump) {
  const fs::path dir = testing::TempDir("daemon_faults_timestamp");
  Config c = ReplayConfig(dir, WriteFaultySession(dir));
  c.pattern_sync = "timestamp";
  const DaemonRun run = RunDaemon(c);
  // Trigger faults do not matter here; the start, the lost frame and the
  // clock jump (which also puts the next frame off the grid) do.
  EXPECT_EQ(Indices(run), AllBut({0, 10, 20}));
  ExpectAllMatchClean(run);
  EXPECT_EQ(run.status.pattern_sync(), "timestamp");
  EXPECT_EQ(run.status.timestamp_jumps(), 2u);
}

TEST(DaemonReplay, FrameTagsTrustTheSource) {
  const fs::path dir = testing::TempDir("daemon_faults_frame");
  Config c = ReplayConfig(dir, WriteFaultySession(dir));
  c.pattern_sync = "frame";
  const DaemonRun run = RunDaemon(c);
  EXPECT_EQ(Indices(run), AllBut({0, 10}));
  ExpectAllMatchClean(run);
}

TEST(DaemonReplay, RecordingAtFullReplaySpeedKeepsEveryFrameAndTrigger) {
  const fs::path dir = testing::TempDir("daemon_record");
  const std::string source = WriteFaultySession(dir);
  Config c = ReplayConfig(dir, source);
  c.record_path = (dir / "recorded.mcap").string();
  const DaemonRun run = RunDaemon(c);
  EXPECT_EQ(run.fields.size(), 24u);
  struct Collect final : io::SessionVisitor {
    std::vector<CameraFrame> frames;
    std::vector<TriggerEvent> triggers;
    std::vector<io::AudioBlock> audio;
    std::vector<io::TranscriptEntry> transcript;
    void OnFrame(const CameraFrame& f) override {
      CameraFrame copy = f;
      copy.image = f.image.clone();
      frames.push_back(copy);
    }
    void OnTrigger(const TriggerEvent& t) override { triggers.push_back(t); }
    void OnAudio(const io::AudioBlock& a) override { audio.push_back(a); }
    void OnTranscript(const io::TranscriptEntry& t) override { transcript.push_back(t); }
  } in, out;
  ASSERT_TRUE(io::ReadSession(source, &in));
  auto info = io::ReadSession(c.record_path, &out);
  ASSERT_TRUE(info) << info.message();
  EXPECT_TRUE(info->file.complete);
  EXPECT_EQ(info->rig.rig_id, "replay-faults");
  ASSERT_EQ(out.frames.size(), in.frames.size());
  for (size_t i = 0; i < in.frames.size(); ++i) {
    EXPECT_EQ(out.frames[i].sequence, in.frames[i].sequence);
    EXPECT_EQ(out.frames[i].sensor_time_ns, in.frames[i].sensor_time_ns);
    EXPECT_EQ(cv::norm(out.frames[i].image, in.frames[i].image, cv::NORM_INF), 0) << "frame " << i;
  }
  ASSERT_EQ(out.triggers.size(), in.triggers.size());
  for (size_t i = 0; i < in.triggers.size(); ++i) {
    EXPECT_EQ(out.triggers[i].sequence, in.triggers[i].sequence);
    EXPECT_EQ(out.triggers[i].pattern_index, in.triggers[i].pattern_index);
  }
  // The session's audio and transcript, through the replay source's
  // AudioSource, are in the recording too.
  ASSERT_EQ(in.audio.size(), 8u);
  ASSERT_EQ(out.audio.size(), in.audio.size());
  for (size_t i = 0; i < in.audio.size(); ++i) {
    EXPECT_EQ(out.audio[i].first_sample, in.audio[i].first_sample);
    EXPECT_EQ(out.audio[i].time_ns, in.audio[i].time_ns);
    EXPECT_EQ(out.audio[i].samples, in.audio[i].samples);
  }
  ASSERT_EQ(out.transcript.size(), 1u);
  EXPECT_EQ(out.transcript[0].text, "the birch canoe");
  EXPECT_EQ(run.status.recorded_frames(), in.frames.size());
  EXPECT_EQ(run.status.recording_dropped(), 0u);
}

TEST(DaemonReplay, ControlErrorsNameTheProblemAndTheDaemonGoesOn) {
  const fs::path dir = testing::TempDir("daemon_control");
  Config c = ReplayConfig(dir, WriteFaultySession(dir));
  c.lossless = false;
  c.replay_rate = 0.25;  // 3 s of frames: time to talk to it
  const DaemonRun run = RunDaemon(c, [&](Daemon&) {
    stream::ControlClient ctl(c.control_endpoint, 5000);
    auto garbage = ctl.RequestBytes(std::string("\xff\xff\xff\x01garbage", 11));
    ASSERT_TRUE(garbage) << garbage.message();
    EXPECT_FALSE(garbage->ok());
    EXPECT_NE(garbage->error().find("not an articula.proto.ControlRequest"), std::string::npos) << garbage->error();
    auto empty = ctl.RequestBytes("");
    ASSERT_TRUE(empty);
    EXPECT_FALSE(empty->ok());
    EXPECT_NE(empty->error().find("sets none of"), std::string::npos) << empty->error();
    auto big = ctl.RequestBytes(std::string(100 * 1024, '\x0a'));
    ASSERT_TRUE(big) << big.message();
    EXPECT_FALSE(big->ok());
    EXPECT_NE(big->error().find("102400 bytes, over the limit of 65536"), std::string::npos) << big->error();
    EXPECT_TRUE(big->has_status());  // the reply still carries the status

    proto::ControlRequest bad_path;
    bad_path.mutable_record_start()->set_path("/proc/articula/cannot.mcap");
    auto refused = ctl.Request(bad_path);
    ASSERT_TRUE(refused);
    EXPECT_FALSE(refused->ok());
    EXPECT_NE(refused->error().find("/proc/articula/cannot.mcap"), std::string::npos) << refused->error();
    EXPECT_FALSE(refused->status().recording());
    EXPECT_FALSE(fs::exists("/proc/articula/cannot.mcap"));

    // Still capturing: the frame count rises (polled, so a loaded machine's
    // slow start or scheduling does not matter; the replay lasts 3 s).
    proto::ControlRequest status;
    status.mutable_status();
    const auto frames_now = [&]() -> int64_t {
      auto r = ctl.Request(status);
      return r && r->ok() ? static_cast<int64_t>(r->status().frames()) : -1;
    };
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    int64_t before = frames_now();
    while (before <= 0 && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      before = frames_now();
    }
    ASSERT_GT(before, 0) << "no frame counted in 20 s";
    int64_t after = frames_now();
    while (after <= before && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      after = frames_now();
    }
    EXPECT_GT(after, before);

    proto::ControlRequest schemas;
    schemas.mutable_schemas();
    auto s = ctl.Request(schemas);
    ASSERT_TRUE(s);
    EXPECT_TRUE(s->ok());
    EXPECT_NE(s->schemas().find("articula/control.proto"), std::string::npos);
    EXPECT_NE(s->schemas().find("articula/stream.proto"), std::string::npos);
  });
  // It kept publishing while it answered; what came is right. (Which 3D
  // frames come is not fixed in real time: the newest wins when behind.)
  EXPECT_GE(run.fields.size(), 5u);
  ExpectAllMatchClean(run);
}

// A session offline, grouped and numbered as `articula reconstruct` does:
// each 3D frame's first camera sequence and its depth payload as the
// publisher encodes it (the wire's bytes).
struct Offline {
  std::map<uint64_t, std::string> payloads;
  std::map<uint64_t, uint64_t> first_sequences;
  reconstruct::SessionDepthStats stats;
};

Offline ReconstructOffline(const std::string& path) {
  Offline o;
  auto rig = reconstruct::ReadRig(path);
  EXPECT_TRUE(rig) << rig.message();
  if (!rig) return o;
  const cv::Matx33d& k = rig->calibration.camera_matrix;
  const io::DepthEncoding encoding{rig->calibration.camera_size.width, rig->calibration.camera_size.height, 0.02,
                                   k(0, 0), k(1, 1), k(0, 2), k(1, 2)};
  auto stats = reconstruct::ForEachDepthField(path, *rig, Triangulator::Options(), nullptr,
                                              [&](const reconstruct::DepthFrame& f, bool*) {
                                                std::vector<uint8_t> payload;
                                                EXPECT_TRUE(io::EncodeDepth(*f.depth, encoding, &payload));
                                                o.payloads[f.id.index] = std::string(payload.begin(), payload.end());
                                                o.first_sequences[f.id.index] = f.id.first_sequence;
                                                return Status::Ok();
                                              });
  EXPECT_TRUE(stats) << stats.message();
  if (stats) o.stats = *stats;
  return o;
}

// record_start comes from the network: it records under record_dir only.
// The hostile tester's paths ("../../x" wrote 25 MB to /tmp, a newline
// forged a log line, a NUL was taken as part of the name) are refused, each
// naming the request; a relative name lands in record_dir; the log quotes
// it; a disk with less than record_min_free_mb free refuses.
TEST(DaemonReplay, RecordingsStayInTheRecordDirectory) {
  const fs::path dir = testing::TempDir("daemon_record_dir");
  const fs::path records = dir / "records";
  fs::create_directories(records);
  Config c = ReplayConfig(dir, WriteFaultySession(dir));
  c.lossless = false;
  c.replay_rate = 0.25;
  c.record_dir = records.string();
  ::testing::internal::CaptureStderr();
  const DaemonRun run = RunDaemon(c, [&](Daemon&) {
    stream::ControlClient ctl(c.control_endpoint, 5000);
    const auto start = [&](const std::string& path) {
      proto::ControlRequest q;
      q.mutable_record_start()->set_path(path);
      return ctl.Request(q);
    };
    const auto refused = [&](const std::string& path, const std::string& needle) {
      auto r = start(path);
      ASSERT_TRUE(r) << r.message();
      EXPECT_FALSE(r->ok()) << path;
      EXPECT_NE(r->error().find(needle), std::string::npos) << r->error();
      EXPECT_FALSE(r->status().recording());
    };
    refused("../../escaped.mcap", "outside the recording directory");
    refused((dir / "beside.mcap").string(), "outside the recording directory");
    refused("/tmp/articula-anywhere.mcap", "outside the recording directory");
    refused("take\narticulad: forged line.mcap", "control characters");
    refused(std::string("take\0.mcap", 10), "control characters");
    refused("take.txt", "expected a .mcap file name");
    refused("", "expected a file name");
    fs::create_symlink(dir, records / "out");  // a link out of the directory does not lead out
    refused("out/linked.mcap", "outside the recording directory");
    auto ok = start("sub/../take.mcap");
    ASSERT_TRUE(ok) << ok.message();
    EXPECT_TRUE(ok->ok()) << ok->error();
    proto::ControlRequest stop;
    stop.mutable_record_stop();
    auto stopped = ctl.Request(stop);
    ASSERT_TRUE(stopped && stopped->ok());
    EXPECT_EQ(stopped->recording().path(), (fs::weakly_canonical(records) / "take.mcap").string());
  });
  const std::string log = ::testing::internal::GetCapturedStderr();
  EXPECT_TRUE(fs::exists(records / "take.mcap"));
  EXPECT_FALSE(fs::exists(dir / "escaped.mcap"));
  EXPECT_FALSE(fs::exists(dir / "beside.mcap"));
  EXPECT_FALSE(fs::exists("/tmp/articula-anywhere.mcap"));
  EXPECT_EQ(log.find("\narticulad: forged line"), std::string::npos) << log;  // quoted: "take\narticulad..."
  EXPECT_NE(log.find("control: recording to \"" + (fs::weakly_canonical(records) / "take.mcap").string() + "\""),
            std::string::npos)
      << log;

  // Less free space than required: refused, naming how much there is.
  c.record_min_free_mb = 1e7;
  const fs::path dir2 = testing::TempDir("daemon_record_full");
  c.publish_endpoint = "ipc://" + (dir2 / "pub").string();
  c.control_endpoint = "ipc://" + (dir2 / "ctl").string();
  RunDaemon(c, [&](Daemon&) {
    stream::ControlClient ctl(c.control_endpoint, 5000);
    proto::ControlRequest q;
    q.mutable_record_start()->set_path("full.mcap");
    auto r = ctl.Request(q);
    ASSERT_TRUE(r) << r.message();
    EXPECT_FALSE(r->ok());
    EXPECT_NE(r->error().find("MB free where 10000000 MB are kept free (record_min_free_mb)"), std::string::npos)
        << r->error();
  });
  EXPECT_FALSE(fs::exists(records / "full.mcap"));
}

// Starts a recording once `frames` camera frames are in (an arbitrary
// point of the stream, usually mid-cycle).
std::function<void(Daemon&)> RecordFrom(uint64_t frames, const std::string& endpoint, const std::string& path) {
  return [=](Daemon& d) {
    while (d.flow_status().frames < frames && !d.finished()) std::this_thread::sleep_for(std::chrono::microseconds(200));
    stream::ControlClient ctl(endpoint, 5000);
    proto::ControlRequest start;
    start.mutable_record_start()->set_path(path);
    auto reply = ctl.Request(start);
    ASSERT_TRUE(reply) << reply.message();
    EXPECT_TRUE(reply->ok()) << reply->error();
  };
}

// The recording's 3D frames are the live ones: same index, same first
// camera sequence, the same depth payload byte for byte; and every live 3D
// frame within the recording's span is in it. A live source in real time
// may drop groups when behind (counted); the recording still holds them.
void ExpectRecordingMatchesLive(const DaemonRun& run, const Offline& off, bool live_may_drop = false) {
  ASSERT_GE(off.payloads.size(), 3u) << "the recording began too late to hold 3D frames";
  for (const auto& [index, payload] : off.payloads) {
    if (live_may_drop && !run.payloads.count(index)) continue;
    ASSERT_TRUE(run.payloads.count(index)) << "3D frame " << index << " offline, not live";
    EXPECT_EQ(off.first_sequences.at(index), run.first_sequences.at(index)) << "3D frame " << index;
    EXPECT_EQ(index, off.first_sequences.at(index) / kPatterns) << "numbered from the stream's sequence 0";
    EXPECT_TRUE(payload == run.payloads.at(index)) << "3D frame " << index << ": depth differs";
  }
  const uint64_t first = off.payloads.begin()->first, last = off.payloads.rbegin()->first;
  for (const auto& [index, payload] : run.payloads)
    if (index >= first && index <= last) {
      EXPECT_TRUE(off.payloads.count(index)) << "3D frame " << index << " live only";
    }
}

TEST(DaemonReplay, ARecordingBegunMidStreamKeepsTheStreamsFrameNumbers) {
  const fs::path dir = testing::TempDir("daemon_identity_replay");
  const Config c = ReplayConfig(dir, WriteFaultySession(dir, {.inject = false}, "clean.mcap"));
  const std::string recording = (dir / "mid.mcap").string();
  const DaemonRun run = RunDaemon(c, RecordFrom(37, c.control_endpoint, recording));
  EXPECT_EQ(Indices(run), AllBut({0}));  // 3D frame 0 lacks its first 3 frames
  const Offline off = ReconstructOffline(recording);
  ExpectRecordingMatchesLive(run, off);
  EXPECT_GT(off.payloads.begin()->first, 0u);
  // The recording's frame labels (what `articula align SESSION` labels)
  // carry the same indices.
  auto speech = reconstruct::ReadSessionSpeech(recording);
  ASSERT_TRUE(speech) << speech.message();
  std::vector<uint64_t> labelled, reconstructed;
  for (const auto& f : speech->frames) labelled.push_back(f.index);
  for (const auto& [index, payload] : off.payloads) reconstructed.push_back(index);
  EXPECT_EQ(labelled, reconstructed);
}

TEST(DaemonReplay, ARecordingOfTheVirtualRigBegunLateKeepsTheStreamsFrameNumbers) {
  const fs::path dir = testing::TempDir("daemon_identity_sim");
  Config c = ReplayConfig(dir, "");
  c.source = "sim";  // in real time (a live source cannot wait)
  c.lossless = false;
  c.sim_seconds = 1.2;  // 240 frames, 48 3D frames
  c.sim_seed = 4;
  const std::string recording = (dir / "late.mcap").string();
  const DaemonRun run = RunDaemon(c, RecordFrom(43, c.control_endpoint, recording));
  const proto::DaemonStatus& s = run.status;
  EXPECT_EQ(run.fields.size() + s.groups_dropped_behind() + s.decode_skipped_behind() + s.decode_dropped_no_output(),
            48u);
  const Offline off = ReconstructOffline(recording);
  ExpectRecordingMatchesLive(run, off, /*live_may_drop=*/true);
  EXPECT_GT(off.payloads.begin()->first, 8u);
  EXPECT_GE(off.payloads.size(), 20u);
}

TEST(DaemonReplay, WithTriggersOnlyLiveAndOfflineGroupAlike) {
  // The frames' tags are noise: only the triggers (with a duplicate, a
  // conflicting one, one off in time, one reporting the wrong pattern, and
  // two that reach the host two frames late) say which pattern each frame saw.
  const fs::path dir = testing::TempDir("daemon_triggers_only");
  const std::string source = WriteFaultySession(dir, {.inject = true, .scramble_tags = true}, "untagged.mcap");
  Config c = ReplayConfig(dir, source);
  c.record_path = (dir / "recorded.mcap").string();
  const DaemonRun run = RunDaemon(c);
  EXPECT_EQ(Indices(run), AllBut({0, 10, 15, 17, 20, 22}));
  ExpectAllMatchClean(run);

  // `articula reconstruct` on the same session and on the daemon's recording of it.
  for (const std::string& session : {source, c.record_path}) {
    SCOPED_TRACE(session);
    const fs::path out = dir / (fs::path(session).stem().string() + "_out");
    const auto cli = ::articula::testing::RunCli("reconstruct " + session + " -o " + out.string() + " --format pcd", dir);
    ASSERT_EQ(cli.code, 0) << cli.err;
    std::set<uint64_t> files;
    for (const auto& e : fs::directory_iterator(out))
      if (e.path().extension() == ".pcd") files.insert(std::stoull(e.path().stem().string()));
    EXPECT_EQ(files, Indices(run));
    const std::string summary = ::articula::testing::Slurp(out / "summary.json");
    const proto::DaemonStatus& s = run.status;
    const auto has = [&](const std::string& key, uint64_t value) {
      EXPECT_NE(summary.find("\"" + key + "\": " + std::to_string(value) + ","), std::string::npos)
          << key << " " << value << " in " << summary;
    };
    EXPECT_NE(summary.find("\"pattern_sync\": \"trigger\""), std::string::npos) << summary;
    has("groups", s.groups());
    has("groups_dropped", s.groups_broken());
    has("frames_without_pattern", s.frames_without_pattern());
    has("trigger_glitches", s.trigger_glitches());
    has("duplicate_triggers", s.duplicate_triggers());
    has("sequence_gaps", s.sequence_gaps());

    const Offline off = ReconstructOffline(session);
    ASSERT_EQ(off.payloads.size(), run.payloads.size());
    for (const auto& [index, payload] : off.payloads) {
      ASSERT_TRUE(run.payloads.count(index)) << index;
      EXPECT_TRUE(payload == run.payloads.at(index)) << "3D frame " << index << ": depth differs";
    }
  }
}

}  // namespace
}  // namespace articula::daemon
