#include "pipeline/speech/frame_labels.h"

#include "pipeline/speech/arpabet.h"

namespace articula::speech {

std::vector<FrameLabel> LabelFrames(const Alignment& alignment, int64_t origin_ns,
                                    const std::vector<FrameSpan>& frames, const VisemeTable& visemes) {
  std::vector<FrameLabel> out;
  out.reserve(frames.size());
  for (const FrameSpan& f : frames) {
    FrameLabel l;
    l.index = f.index;
    l.time_ns = f.first_ns + (f.last_ns - f.first_ns) / 2;
    const double t = static_cast<double>(l.time_ns - origin_ns) * 1e-9;
    const AlignedPhone* p = t >= 0 && t < alignment.duration_s ? alignment.PhoneAt(t) : nullptr;
    l.phone = p != nullptr ? p->phone : kSilence;
    l.word = p != nullptr ? p->word : -1;
    l.phone_index = p != nullptr ? static_cast<int>(p - alignment.phones.data()) : -1;
    l.viseme = visemes.ClassOf(l.phone);
    out.push_back(std::move(l));
  }
  return out;
}

}  // namespace articula::speech
