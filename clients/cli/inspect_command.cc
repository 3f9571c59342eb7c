// articula inspect: what a session holds: channels, counts, duration, frame
// rate, gaps in the camera's sequence numbers and the rig description.
#include <algorithm>
#include <cinttypes>
#include <cstdio>
#include <map>
#include <set>
#include <sstream>

#include "clients/cli/args.h"
#include "clients/cli/commands.h"
#include "clients/cli/inspect_space.h"
#include "pipeline/core/json_string.h"
#include "pipeline/io/session.h"

namespace articula::cli {

namespace {

int Fail(const std::string& message) {
  std::fprintf(stderr, "articula inspect: error: %s\n", message.c_str());
  return 2;
}

// Counts what the session really holds: a frame, trigger or audio block
// stored twice (a duplicated chunk) is counted once, and reported.
struct FrameStats final : io::SessionVisitor {
  uint64_t frames = 0, first_seq = 0, last_seq = 0, missing = 0, triggers = 0, audio_samples = 0;
  uint64_t duplicate_frames = 0, duplicate_triggers = 0, duplicate_audio_blocks = 0;
  int64_t first_time = 0, last_time = 0;
  int audio_rate = 0;
  std::vector<std::pair<uint64_t, uint64_t>> gaps;  // (last sequence before, frames missing)
  std::vector<std::string> transcript;
  std::vector<std::pair<uint64_t, int64_t>> seen;  // (sequence, sensor time) of every frame read
  std::set<uint64_t> trigger_sequences;
  std::map<uint64_t, uint64_t> audio_blocks;       // first sample -> samples

  void OnFrame(const CameraFrame& f) override { seen.emplace_back(f.sequence, f.sensor_time_ns); }
  void OnTrigger(const io::TriggerEvent& t) override {
    if (trigger_sequences.insert(t.sequence).second) ++triggers; else ++duplicate_triggers;
  }
  void OnAudio(const io::AudioBlock& a) override {
    audio_rate = a.sample_rate_hz;
    if (!audio_blocks.emplace(a.first_sample, a.samples.size() / static_cast<size_t>(std::max(a.channels, 1))).second)
      ++duplicate_audio_blocks;
  }
  void OnTranscript(const io::TranscriptEntry& t) override { transcript.push_back(t.text); }
  // The counts, gaps and ends, by sequence.
  void Finish() {
    std::sort(seen.begin(), seen.end());
    for (size_t i = 0; i < seen.size(); ++i) {
      if (i > 0 && seen[i].first == seen[i - 1].first) {
        ++duplicate_frames;
        continue;
      }
      if (frames > 0 && seen[i].first > last_seq + 1) {
        missing += seen[i].first - last_seq - 1;
        gaps.emplace_back(last_seq, seen[i].first - last_seq - 1);
      }
      if (frames == 0) {
        first_seq = seen[i].first;
        first_time = seen[i].second;
      }
      last_seq = seen[i].first;
      last_time = seen[i].second;
      ++frames;
    }
    for (const auto& [first, samples] : audio_blocks) audio_samples += samples;
  }
};

}  // namespace

int InspectCommand(int argc, char** argv) {
  auto args = ParseArgs(argc, argv, 1, {}, {"--json", "--help", "-h"}, {});
  if (!args) return Fail(args.message());
  if (args->Has("--help") || args->Has("-h")) {
    std::printf("usage: articula inspect SESSION.mcap|SPACE.mcap [--json]\n");
    return 0;
  }
  if (args->positional.size() != 1)
    return Fail("expected one session or viseme space file (usage: articula inspect FILE.mcap [--json])");
  const std::string path = args->positional[0];
  if (IsVisemeSpaceFile(path)) return InspectVisemeSpace(path, args->Has("--json"));
  FrameStats stats;
  auto info = io::ReadSession(path, &stats);
  if (!info) return Fail(info.message());
  stats.Finish();
  if (!info->file.warning.empty()) std::fprintf(stderr, "articula inspect: warning: %s\n", info->file.warning.c_str());

  uint64_t t0 = UINT64_MAX, t1 = 0;
  for (const auto& c : info->channels)
    if (c.messages) {
      t0 = std::min(t0, c.first_time_ns);
      t1 = std::max(t1, c.last_time_ns);
    }
  const double duration_s = t1 > t0 && t0 != UINT64_MAX ? (t1 - t0) * 1e-9 : 0.0;
  // The camera's rate from its own counter and clock, so dropped frames do
  // not lower it: (last - first sequence) / (last - first sensor time).
  const double frame_rate = stats.frames > 1 && stats.last_time > stats.first_time
                                ? (stats.last_seq - stats.first_seq) / ((stats.last_time - stats.first_time) * 1e-9)
                                : 0.0;
  const auto& rig = info->rig;
  const double baseline = info->has_rig ? cv::norm(rig.calibration.ProjectorCentreInCam()) : 0.0;

  if (args->Has("--json")) {
    std::ostringstream j;
    j << "{\"file\":" << JsonString(path) << ",\"complete\":" << (info->file.complete ? "true" : "false")
      << ",\"warning\":" << JsonString(info->file.warning) << ",\"duration_s\":" << duration_s
      << ",\"frames\":" << stats.frames << ",\"frame_rate_hz\":" << frame_rate << ",\"first_sequence\":" << stats.first_seq
      << ",\"last_sequence\":" << stats.last_seq << ",\"missing_frames\":" << stats.missing << ",\"gaps\":[";
    for (size_t i = 0; i < stats.gaps.size(); ++i)
      j << (i ? "," : "") << "{\"after\":" << stats.gaps[i].first << ",\"missing\":" << stats.gaps[i].second << "}";
    j << "],\"duplicate_frames\":" << stats.duplicate_frames << ",\"triggers\":" << stats.triggers
      << ",\"duplicate_triggers\":" << stats.duplicate_triggers << ",\"audio_samples\":" << stats.audio_samples
      << ",\"duplicate_audio_blocks\":" << stats.duplicate_audio_blocks
      << ",\"audio_rate_hz\":" << stats.audio_rate << ",\"channels\":[";
    for (size_t i = 0; i < info->channels.size(); ++i) {
      const auto& c = info->channels[i];
      j << (i ? "," : "") << "{\"topic\":" << JsonString(c.topic) << ",\"schema\":" << JsonString(c.schema)
        << ",\"messages\":" << c.messages << "}";
    }
    j << "],\"rig\":";
    if (info->has_rig) {
      j << "{\"rig_id\":" << JsonString(rig.rig_id) << ",\"codec\":" << JsonString(rig.codec.name)
        << ",\"periods\":" << rig.codec.periods << ",\"bits\":" << rig.codec.bits << ",\"threshold\":" << rig.codec.threshold
        << ",\"camera\":[" << rig.calibration.camera_size.width << "," << rig.calibration.camera_size.height << "]"
        << ",\"projector\":[" << rig.calibration.projector_size.width << "," << rig.calibration.projector_size.height << "]"
        << ",\"baseline_mm\":" << baseline << ",\"pattern_sync\":" << JsonString(sync::PatternSourceName(rig.sync.patterns.mode))
        << ",\"frame_period_ns\":" << rig.sync.patterns.frame_period_ns << ",\"sequence_origin\":";
      if (rig.sync.sequence_origin) {
        j << *rig.sync.sequence_origin;
      } else {
        j << "null";
      }
      j << "}";
    } else {
      j << "null";
    }
    j << "}";
    std::printf("%s\n", j.str().c_str());
    return 0;
  }
  std::printf("%s: %s, %.3f s\n", path.c_str(), info->file.complete ? "complete" : "INCOMPLETE (see warning)", duration_s);
  std::printf("  camera: %" PRIu64 " frames at %.1f Hz, sequence %" PRIu64 "..%" PRIu64 ", %" PRIu64 " missing in %zu gaps\n",
              stats.frames, frame_rate, stats.first_seq, stats.last_seq, stats.missing, stats.gaps.size());
  for (size_t i = 0; i < std::min<size_t>(stats.gaps.size(), 10); ++i)
    std::printf("    gap after sequence %" PRIu64 ": %" PRIu64 " frames\n", stats.gaps[i].first, stats.gaps[i].second);
  std::printf("  projector triggers: %" PRIu64 "; audio: %.2f s at %d Hz; transcript: %zu entries\n", stats.triggers,
              stats.audio_rate ? static_cast<double>(stats.audio_samples) / stats.audio_rate : 0.0, stats.audio_rate,
              stats.transcript.size());
  if (stats.duplicate_frames + stats.duplicate_triggers + stats.duplicate_audio_blocks > 0)
    std::printf("  stored twice and counted once: %" PRIu64 " frames, %" PRIu64 " triggers, %" PRIu64 " audio blocks\n",
                stats.duplicate_frames, stats.duplicate_triggers, stats.duplicate_audio_blocks);
  if (info->has_rig) {
    // The codec's options as stored; 0 periods and a negative threshold mean
    // the codec's defaults, bits apply to gray only.
    std::string opts = rig.codec.periods > 0 ? "periods " + std::to_string(rig.codec.periods) : "default periods";
    if (rig.codec.name == "gray") opts += ", bits " + std::to_string(rig.codec.bits);
    char threshold[48];
    if (rig.codec.threshold >= 0)
      std::snprintf(threshold, sizeof threshold, ", threshold %g", rig.codec.threshold);
    else
      std::snprintf(threshold, sizeof threshold, ", default threshold");
    opts += threshold;
    std::printf("  rig %s: camera %dx%d, projector %dx%d, baseline %.1f mm, codec %s (%s)\n", rig.rig_id.c_str(),
                rig.calibration.camera_size.width, rig.calibration.camera_size.height,
                rig.calibration.projector_size.width, rig.calibration.projector_size.height, baseline,
                rig.codec.name.c_str(), opts.c_str());
    // How its frames group into 3D frames, and where their numbering starts.
    const std::string origin = rig.sync.sequence_origin ? "camera sequence " + std::to_string(*rig.sync.sequence_origin)
                                                        : "its first frame (not recorded)";
    std::printf("  pattern sync: %s, frame period %.3f ms; 3D frames numbered from %s\n",
                sync::PatternSourceName(rig.sync.patterns.mode), rig.sync.patterns.frame_period_ns * 1e-6,
                origin.c_str());
  } else
    std::printf("  rig: no rig description (metadata '%s' and attachment '%s')\n", io::kRigMetadata,
                io::kCalibrationAttachment);
  std::printf("  channels:\n");
  for (const auto& c : info->channels)
    std::printf("    %-20s %-30s %8" PRIu64 " messages\n", c.topic.c_str(), c.schema.c_str(), c.messages);
  return 0;
}

}  // namespace articula::cli
