#include "pipeline/codec/codec_factory.h"

#include <cmath>

#include "pipeline/codec/gray_code.h"
#include "pipeline/codec/phase_shift_2x3.h"
#include "pipeline/codec/phase_shift_3.h"
#include "pipeline/codec/phase_shift_3_plus_2.h"

namespace articula::codec {

const std::vector<std::string>& CodecNames() {
  static const std::vector<std::string> kNames = {"ps3+2", "ps2x3", "ps3", "gray"};
  return kNames;
}

bool CodecOptions::IsValid(std::string* error) const {
  auto fail = [&](std::string m) {
    if (error) *error = std::move(m);
    return false;
  };
  bool known = false;
  for (const auto& n : CodecNames()) known = known || n == name;
  if (!known) {
    std::string list;
    for (const auto& n : CodecNames()) list += (list.empty() ? "" : ", ") + n;
    return fail("unknown codec '" + name + "': expected one of " + list);
  }
  if (projector_size.width <= 0 || projector_size.height <= 0)
    return fail("codec " + name + ": projector size must be positive");
  if (periods < 0) return fail("codec " + name + ": periods must be positive, got " + std::to_string(periods));
  if (periods > projector_size.width / 2)
    return fail("codec " + name + ": " + std::to_string(periods) + " periods leave less than 2 projector columns per period");
  if (name == "gray") {
    const int column_bits = GrayCode::ColumnBits(projector_size.width);
    if (bits < 1 || bits > column_bits || bits > 30)
      return fail("codec gray: bits must be 1.." + std::to_string(column_bits) + " for a " +
                  std::to_string(projector_size.width) + "-column projector, got " + std::to_string(bits));
  }
  if (!std::isfinite(threshold)) return fail("codec " + name + ": threshold must be a finite number (negative: the codec's default)");
  if (threshold > 765) return fail("codec " + name + ": threshold " + std::to_string(threshold) + " exceeds any 8-bit signal");
  return true;
}

Expected<std::unique_ptr<Codec>> CreateCodec(const CodecOptions& o) {
  std::string error;
  if (!o.IsValid(&error)) return Status::Error(error);
  auto pick = [](double value, double fallback) { return value < 0 ? fallback : value; };
  auto periods = [&](int fallback) { return o.periods == 0 ? fallback : o.periods; };
  std::unique_ptr<Codec> codec;
  if (o.name == "ps3+2")
    codec = std::make_unique<PhaseShift3Plus2>(o.projector_size, periods(PhaseShift3Plus2::kDefaultPeriods),
                                               pick(o.threshold, PhaseShift3Plus2::kDefaultThreshold));
  else if (o.name == "ps2x3")
    codec = std::make_unique<PhaseShift2x3>(o.projector_size, periods(PhaseShift2x3::kDefaultPeriods),
                                            pick(o.threshold, PhaseShift2x3::kDefaultThreshold));
  else if (o.name == "ps3")
    codec = std::make_unique<PhaseShift3>(o.projector_size, periods(PhaseShift3::kDefaultPeriods),
                                          pick(o.threshold, PhaseShift3::kDefaultThreshold));
  else
    codec = std::make_unique<GrayCode>(o.projector_size, o.bits, pick(o.threshold, GrayCode::kDefaultThreshold));
  return codec;
}

}  // namespace articula::codec
