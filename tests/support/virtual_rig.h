// The virtual rig as the registration tests use it: a speaking, swaying
// head (Festival's timeline of Harvard sentence 1, so the mouth opens wide
// on "aa" and "ae" and the eyes blink at 0.6 s), its 3D frames
// reconstructed by the real decoder and triangulator, and the ground truth
// of each 3D frame.
#pragma once

#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "pipeline/codec/codec_factory.h"
#include "pipeline/sim/head_script.h"
#include "pipeline/sim/rig_simulator.h"
#include "pipeline/triangulate/triangulator.h"
#include "tests/support/harvard_phones.h"

namespace articula::testing {


class VirtualRig {
 public:
  // `speaking`: the Harvard sentence, else a silent face; `motion` the head's.
  VirtualRig(bool speaking, const sim::HeadMotionOptions& motion, uint64_t seed,
             const sim::RigSimulatorOptions& options = sim::RigSimulatorOptions())
      : owned_(std::in_place,
               speaking ? std::optional<speech::Coarticulation>(
                              speech::Coarticulation(HarvardOnePhones(), speech::CoarticulationOptions()))
                        : std::nullopt,
               motion, seed) {
    Build(&*owned_, options);
  }
  // Another head script, which must outlive the rig.
  VirtualRig(const sim::HeadScript* head_script, const sim::RigSimulatorOptions& options) {
    Build(head_script, options);
  }
  bool ok() const { return sim_ && codec_ && triangulator_; }
  sim::RigSimulator& sim() { return *sim_; }

  // 3D frame `group`: reconstructed, and its truth (optional).
  void Reconstruct(uint64_t group, DepthField* depth, sim::GroupTruth* truth = nullptr) {
    const int n = sim_->pattern_count();
    std::vector<cv::Mat> frames;
    for (int j = 0; j < n; ++j) {
      CameraFrame f;
      sim_->RenderFrame(group * static_cast<uint64_t>(n) + static_cast<uint64_t>(j), &f);
      frames.push_back(f.image.clone());
    }
    codec::DecodedGroup decoded;
    ASSERT_TRUE(codec_->Decode(frames, &decoded));
    ASSERT_TRUE(triangulator_->Triangulate(&decoded, depth));
    // The triangulator reuses its buffers: the caller keeps its own.
    depth->points_mm = depth->points_mm.clone();
    depth->texture = depth->texture.clone();
    depth->valid = depth->valid.clone();
    if (truth) sim_->RenderTruth(group, truth);
  }

 private:
  void Build(const sim::HeadScript* head_script, const sim::RigSimulatorOptions& options) {
    auto sim = sim::RigSimulator::Create(options, head_script);
    EXPECT_TRUE(sim) << sim.message();
    if (!sim) return;
    sim_ = std::move(*sim);
    auto codec = codec::CreateCodec(sim_->codec());
    EXPECT_TRUE(codec) << codec.message();
    codec_ = std::move(*codec);
    auto tri = Triangulator::Create(sim_->calibration());
    EXPECT_TRUE(tri) << tri.message();
    triangulator_.emplace(std::move(*tri));
  }

  std::optional<sim::HeadScript> owned_;
  std::unique_ptr<sim::RigSimulator> sim_;
  std::unique_ptr<codec::Codec> codec_;
  std::optional<Triangulator> triangulator_;
};

}  // namespace articula::testing
