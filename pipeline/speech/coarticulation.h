// Articulation over time from a phone timeline: each phone sets targets for a
// few articulatory parameters, blended by dominance functions in the manner of
// Cohen and Massaro (1993): phone i dominates parameter p with
//   D_ip(t) = alpha_ip * exp(-theta_p * |t - c_i|)
// around its centre c_i, and p(t) = sum_i D_ip T_ip / sum_i D_ip. Bilabials
// (p b m) dominate lip closure strongly and narrowly, so the lips close on
// them whatever surrounds them; vowels dominate the jaw. This is deliberately
// not the linear interpolation between targets that synthesis uses, so
// synthesis can be scored against the virtual rig's motion.
#pragma once

#include <vector>

#include "pipeline/core/status.h"
#include "pipeline/speech/phone_timeline.h"

namespace articula::speech {

struct Articulation {
  double jaw_open_mm = 0;  // 0 (closed teeth) .. ~20
  double lip_round = 0;    // 0..1 (uw, w)
  double lip_spread = 0;   // 0..1 (iy)
  double lip_closure = 0;  // 0..1 (1: lips pressed together, p b m)
  double tongue_up = 0;    // 0..1 (tip at the alveolar ridge, t d n l s z)
  // Vertical distance between the lips, mm: the jaw's opening carried by
  // the lips, less rounding's protrusion, zero when closed.
  double LipApertureMm() const;
};

struct CoarticulationOptions {
  double theta_jaw = 25;      // 1/s: vowels spread over ~+-80 ms
  double theta_lips = 30;     // 1/s: rounding anticipates over ~+-70 ms
  double theta_closure = 60;  // 1/s: a narrow, strong closure for p b m
  bool IsValid(std::string* error) const;
};

// Targets of one phone (Festival/ARPAbet name); unknown phones are neutral.
Articulation PhoneTarget(const std::string& phone);

class Coarticulation {
 public:
  Coarticulation(std::vector<Phone> phones, const CoarticulationOptions& options);
  Articulation At(double t_s) const;
  double duration_s() const { return phones_.empty() ? 0.0 : phones_.back().end_s; }
  const std::vector<Phone>& phones() const { return phones_; }

 private:
  std::vector<Phone> phones_;
  std::vector<Articulation> targets_;
  std::vector<Articulation> alpha_;
  CoarticulationOptions options_;
};

}  // namespace articula::speech
