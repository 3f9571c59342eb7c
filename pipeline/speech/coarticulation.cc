#include "pipeline/speech/coarticulation.h"

#include <algorithm>
#include <cmath>
#include <map>

namespace articula::speech {

double Articulation::LipApertureMm() const {
  // The lips open about 0.6 mm per mm of jaw opening plus a resting gap of
  // 2 mm when the jaw opens at all; rounding narrows them, closure shuts them.
  const double open = jaw_open_mm > 0.5 ? 2.0 + 0.6 * jaw_open_mm : 0.0;
  return std::max(0.0, open * (1.0 - 0.35 * lip_round) * (1.0 - lip_closure));
}

bool CoarticulationOptions::IsValid(std::string* error) const {
  if (!(theta_jaw > 0 && theta_lips > 0 && theta_closure > 0)) {
    if (error) *error = "coarticulation: dominance rates (theta) must be positive";
    return false;
  }
  return true;
}

namespace {

struct Target {
  double jaw, round, spread, closure, tongue;
};

const std::map<std::string, Target>& Targets() {
  // Jaw openings (mm at the incisors) follow typical speech ranges: open
  // vowels 12-18, close vowels 3-6, consonants 2-6.
  static const std::map<std::string, Target> kTargets = {
      {"pau", {1, 0, 0, 0.0, 0}},   {"aa", {18, 0, 0.1, 0, 0}}, {"ae", {15, 0, 0.5, 0, 0}},
      {"ah", {12, 0, 0.1, 0, 0}},   {"ao", {14, 0.6, 0, 0, 0}}, {"aw", {16, 0.4, 0, 0, 0}},
      {"ax", {8, 0, 0, 0, 0}},      {"ay", {15, 0, 0.3, 0, 0}}, {"eh", {10, 0, 0.5, 0, 0}},
      {"er", {8, 0.3, 0, 0, 0.3}},  {"ey", {9, 0, 0.7, 0, 0}},  {"ih", {6, 0, 0.7, 0, 0}},
      {"iy", {4, 0, 1.0, 0, 0}},    {"ow", {12, 0.8, 0, 0, 0}}, {"oy", {12, 0.7, 0, 0, 0}},
      {"uh", {7, 0.5, 0, 0, 0}},    {"uw", {5, 1.0, 0, 0, 0}},  {"b", {3, 0, 0, 1, 0}},
      {"p", {3, 0, 0, 1, 0}},       {"m", {3, 0, 0, 1, 0}},     {"f", {3, 0, 0, 0.6, 0}},
      {"v", {3, 0, 0, 0.6, 0}},     {"w", {4, 1.0, 0, 0, 0}},   {"r", {5, 0.4, 0, 0, 0.3}},
      {"l", {5, 0, 0, 0, 1}},       {"t", {4, 0, 0, 0, 1}},     {"d", {4, 0, 0, 0, 1}},
      {"n", {4, 0, 0, 0, 1}},       {"s", {2, 0, 0.3, 0, 1}},   {"z", {2, 0, 0.3, 0, 1}},
      {"th", {4, 0, 0, 0, 0.8}},    {"dh", {4, 0, 0, 0, 0.8}},  {"sh", {3, 0.5, 0, 0, 0.6}},
      {"zh", {3, 0.5, 0, 0, 0.6}},  {"ch", {3, 0.5, 0, 0, 0.7}}, {"jh", {3, 0.5, 0, 0, 0.7}},
      {"k", {5, 0, 0, 0, 0}},       {"g", {5, 0, 0, 0, 0}},     {"ng", {5, 0, 0, 0, 0}},
      {"hh", {8, 0, 0, 0, 0}},      {"y", {4, 0, 0.6, 0, 0}},
  };
  return kTargets;
}

bool IsVowel(const std::string& p) {
  return p.size() == 2 && std::string("aeiou").find(p[0]) != std::string::npos;
}

}  // namespace

Articulation PhoneTarget(const std::string& phone) {
  const auto& t = Targets();
  auto it = t.find(phone);
  const Target x = it == t.end() ? Target{6, 0, 0, 0, 0} : it->second;
  return {x.jaw, x.round, x.spread, x.closure, x.tongue};
}

Coarticulation::Coarticulation(std::vector<Phone> phones, const CoarticulationOptions& options)
    : phones_(std::move(phones)), options_(options) {
  for (const Phone& p : phones_) {
    targets_.push_back(PhoneTarget(p.name));
    const bool vowel = IsVowel(p.name);
    const bool bilabial = p.name == "p" || p.name == "b" || p.name == "m";
    const bool rounded = targets_.back().lip_round > 0.5;
    // Dominance strengths (alpha): who wins each parameter when phones meet.
    Articulation a;
    a.jaw_open_mm = vowel ? 1.0 : (p.name == "pau" ? 0.3 : 0.5);
    a.lip_round = rounded ? 1.0 : 0.3;
    a.lip_spread = targets_.back().lip_spread > 0.5 ? 0.8 : 0.3;
    a.lip_closure = bilabial ? 1.0 : (p.name == "f" || p.name == "v" ? 0.6 : 0.3);
    a.tongue_up = targets_.back().tongue_up > 0.5 ? 1.0 : 0.3;
    alpha_.push_back(a);
  }
}

Articulation Coarticulation::At(double t) const {
  Articulation num, den;
  const double thetas[5] = {options_.theta_jaw, options_.theta_lips, options_.theta_lips, options_.theta_closure,
                            options_.theta_jaw};
  for (size_t i = 0; i < phones_.size(); ++i) {
    const double dist = std::abs(t - phones_[i].centre_s());
    if (dist > 0.6) continue;  // exp(-25 * 0.6) < 1e-6: no influence
    const double* a = &alpha_[i].jaw_open_mm;
    const double* x = &targets_[i].jaw_open_mm;
    double* n = &num.jaw_open_mm;
    double* d = &den.jaw_open_mm;
    for (int k = 0; k < 5; ++k) {
      const double dom = a[k] * std::exp(-thetas[k] * dist);
      n[k] += dom * x[k];
      d[k] += dom;
    }
  }
  Articulation out;
  double* o = &out.jaw_open_mm;
  const double* n = &num.jaw_open_mm;
  const double* d = &den.jaw_open_mm;
  for (int k = 0; k < 5; ++k) o[k] = d[k] > 0 ? n[k] / d[k] : 0.0;
  return out;
}

}  // namespace articula::speech
