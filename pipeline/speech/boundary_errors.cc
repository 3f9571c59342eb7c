#include "pipeline/speech/boundary_errors.h"

#include <algorithm>
#include <cmath>

#include "pipeline/speech/arpabet.h"

namespace articula::speech {

void BoundaryErrors::Add(const BoundaryErrors& other) {
  reference_boundaries += other.reference_boundaries;
  errors_s.insert(errors_s.end(), other.errors_s.begin(), other.errors_s.end());
}

BoundaryErrors CompareBoundaries(const std::vector<Phone>& reference, const Alignment& aligned) {
  // The reference in ARPAbet, neighbouring silences merged.
  std::vector<Phone> ref;
  for (const Phone& p : reference) {
    std::string name = FestivalToArpabet(p.name);
    if (name.empty()) name = p.name;
    if (!ref.empty() && name == kSilence && ref.back().name == kSilence) {
      ref.back().end_s = p.end_s;
      continue;
    }
    ref.push_back({name, p.start_s, p.end_s});
  }
  const auto match = [&](const Phone& r, bool same_name) {
    int best = -1;
    double best_overlap = 0;
    for (size_t j = 0; j < aligned.phones.size(); ++j) {
      const AlignedPhone& a = aligned.phones[j];
      if (same_name && a.phone != r.name) continue;
      const double overlap = std::min(a.end_s, r.end_s) - std::max(a.start_s, r.start_s);
      if (overlap > best_overlap) {
        best_overlap = overlap;
        best = static_cast<int>(j);
      }
    }
    return best;
  };
  BoundaryErrors out;
  std::vector<int> m(ref.size());
  for (size_t i = 0; i < ref.size(); ++i) {
    m[i] = match(ref[i], true);
    if (m[i] < 0) m[i] = match(ref[i], false);
  }
  for (size_t i = 0; i + 1 < ref.size(); ++i) {
    ++out.reference_boundaries;
    if (m[i] >= 0 && m[i + 1] == m[i] + 1) out.errors_s.push_back(aligned.phones[m[i]].end_s - ref[i].end_s);
  }
  return out;
}

BoundarySummary Summarize(const BoundaryErrors& e) {
  BoundarySummary s;
  s.boundaries = e.reference_boundaries;
  s.found = static_cast<int>(e.errors_s.size());
  if (s.found == 0) return s;
  std::vector<double> a;
  double sum = 0;
  for (double x : e.errors_s) {
    a.push_back(std::abs(x) * 1000);
    sum += x * 1000;
  }
  std::sort(a.begin(), a.end());
  const auto quantile = [&](double q) { return a[std::min(a.size() - 1, static_cast<size_t>(q * (a.size() - 1) + 0.5))]; };
  s.median_abs_ms = a.size() % 2 ? a[a.size() / 2] : 0.5 * (a[a.size() / 2 - 1] + a[a.size() / 2]);
  s.p90_abs_ms = quantile(0.9);
  s.mean_ms = sum / s.found;
  const auto within = [&](double ms) {
    return static_cast<double>(std::count_if(a.begin(), a.end(), [&](double x) { return x <= ms; })) / s.boundaries;
  };
  s.within_20ms = within(20);
  s.within_30ms = within(30);
  return s;
}

}  // namespace articula::speech
