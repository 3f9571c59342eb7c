// How far an alignment's phone boundaries are from a reference timeline
// (Festival's segment times for synthesised speech). Phones are matched by
// time overlap, not by position in the sequence, since the aligner's
// pronunciation may differ from the synthesiser's (an extra schwa, a
// dropped t, IH for AH): each reference phone's match is the aligned phone
// of the same name that overlaps it most, or failing one, the aligned phone
// that overlaps it most. A boundary between reference phones a and b
// is found when their matches are neighbours in the alignment; its error is
// the time between the two boundaries. Boundaries between two silences are
// not boundaries.
#pragma once

#include <vector>

#include "pipeline/speech/alignment.h"
#include "pipeline/speech/phone_timeline.h"

namespace articula::speech {

struct BoundaryErrors {
  int reference_boundaries = 0;   // inside the reference timeline
  std::vector<double> errors_s;   // signed (aligned - reference), one per found boundary
  int missed() const { return reference_boundaries - static_cast<int>(errors_s.size()); }
  void Add(const BoundaryErrors& other);
};

// `reference` phones are Festival's radio set or ARPAbet (FestivalToArpabet
// reads both); `aligned` is the aligner's result on the same audio.
BoundaryErrors CompareBoundaries(const std::vector<Phone>& reference, const Alignment& aligned);

struct BoundarySummary {
  int boundaries = 0, found = 0;
  double median_abs_ms = 0, mean_ms = 0, p90_abs_ms = 0;
  double within_20ms = 0, within_30ms = 0;  // fractions of all reference boundaries (missed ones count as outside)
};
BoundarySummary Summarize(const BoundaryErrors& errors);

}  // namespace articula::speech
