// Coarticulation by dominance (Cohen and Massaro 1993) in the viseme space:
// each spoken phone i pulls the face towards its target T_i with a
// strength that fades away from the phone's centre c_i,
//   D_i(t) = alpha_i exp(-theta |t - c_i|),   a(t) = sum_i D_i(t) T_i / sum_i D_i(t),
// so a tight phone (small within-cluster spread: large alpha) holds its
// shape and a loose one takes its neighbours'. Closures (/p b m/) have
// their own strength and rate and keep their core as target, where the
// lips meet, so they close whatever surrounds them. The path is a convex
// blend of targets, so it stays within their range. The rest is learned
// from the space's own training frames (analysis by synthesis): for given
// rates the path is linear in the targets, so the targets are one
// least-squares fit (a ridge towards each core mean) and the rates the
// grid point whose fit is best. Nothing is fitted on the speech animated.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "pipeline/core/status.h"
#include "pipeline/model/viseme_space.h"
#include "pipeline/synth/phone_slots.h"

namespace articula::synth {

struct DominanceOptions {
  std::vector<double> rates = {10, 15, 20, 25, 30, 40, 50, 60};   // theta candidates, 1/s
  std::vector<double> closure_rates = {30, 45, 60, 90, 120};       // a closure's theta candidates
  std::vector<double> closure_strengths = {3, 10, 30};             // a closure's alpha, times a tight phone's
  double variance_floor = 0.05;   // of the total variance, added to a cluster's spread
  double ridge = 20;              // a target's pull to its core mean, in training frames' worth
  double unknown_strength = 0.05; // a phone the space never saw (drawn to the SIL cluster or the mean)
  double max_target_sd = 4;       // learned targets are kept within this many standard deviations
  double reach_s = 0.5;           // phones farther than this from an instant do not count
  double max_gap_factor = 1.5;    // training frames farther apart than this many periods start a new run
  std::vector<std::string> closures = {"P", "B", "M"};
  bool IsValid(std::string* error) const;
};

struct DominanceModel {
  Eigen::MatrixXd targets;        // k x clusters
  std::vector<double> strength;   // alpha per cluster
  std::vector<bool> closure;      // per cluster
  double rate = 0, closure_rate = 0, closure_strength = 0;
  double reach_s = 0.5, unknown_strength = 0.05;
  int frames = 0, runs = 0;       // the training frames fitted, in runs of consecutive frames
  double rms = 0, core_rms = 0;   // the fit's residual (the space's units) with the learned and with the core targets
};

// Fails when the space holds too few timed training frames.
Expected<DominanceModel> LearnDominance(const model::VisemeSpace& space, const DominanceOptions& options = {});

// The path at `fps`: each slot's blend at its middle, then the slots of
// each frame averaged (as the paper's). k x frames.
Eigen::MatrixXf DominancePath(const model::VisemeSpace& space, const DominanceModel& model,
                              const std::vector<PhoneSlot>& slots, double fps, double slot_s = 0.01);

}  // namespace articula::synth
