#include "clients/cli/align_picture.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "pipeline/io/atomic_file.h"
#include "pipeline/speech/arpabet.h"

namespace articula::cli {

namespace {

constexpr int kRate = 16000, kHop = 160, kWindow = 400, kFft = 512;
constexpr int kPxPerFrame = 3;
constexpr int kWaveH = 60, kSpecH = 200, kTierH = 28, kAxisH = 18, kLabelW = 70;

const cv::Scalar kInk(40, 40, 40), kPaper(255, 255, 255), kWordLine(30, 30, 200), kPhoneLine(200, 140, 40),
    kUnmatched(170, 170, 255), kSilence(235, 235, 235);

// Log power spectrum of each 10 ms frame: rows 0 (8 kHz) .. 255 (0 Hz).
cv::Mat1b Spectrogram(std::span<const int16_t> audio, int frames) {
  cv::Mat1f power(kFft / 2, frames, 0.0f);
  cv::Mat1f window(1, kFft, 0.0f);
  cv::Mat spectrum;
  std::vector<float> hamming(kWindow);
  for (int i = 0; i < kWindow; ++i) hamming[i] = static_cast<float>(0.54 - 0.46 * std::cos(2 * M_PI * i / (kWindow - 1)));
  for (int f = 0; f < frames; ++f) {
    window.setTo(0);
    for (int i = 0; i < kWindow; ++i) {
      const size_t s = static_cast<size_t>(f) * kHop + static_cast<size_t>(i);
      if (s < audio.size()) window(0, i) = hamming[i] * audio[s] / 32768.0f;
    }
    cv::dft(window, spectrum, cv::DFT_COMPLEX_OUTPUT);
    for (int k = 0; k < kFft / 2; ++k) {
      const cv::Vec2f c = spectrum.at<cv::Vec2f>(0, k);
      power(kFft / 2 - 1 - k, f) = 10 * std::log10(c[0] * c[0] + c[1] * c[1] + 1e-12f);
    }
  }
  double lo = 0, hi = 0;
  cv::minMaxLoc(power, &lo, &hi);
  lo = std::max(lo, hi - 70);  // 70 dB of range, as Praat shows by default
  cv::Mat1b out;
  power.convertTo(out, CV_8U, -255.0 / (hi - lo), 255.0 * hi / (hi - lo));  // loud is dark
  return out;
}

struct Box {
  double start, end;
  std::string label;
  bool unmatched = false;
};

void DrawTier(cv::Mat3b& img, int top, const std::string& name, const std::vector<Box>& boxes, double max_s,
              const cv::Scalar& line) {
  const auto x = [&](double t) { return kLabelW + static_cast<int>(std::lround(t * 100 * kPxPerFrame)); };
  cv::putText(img, name, {4, top + 18}, cv::FONT_HERSHEY_SIMPLEX, 0.4, kInk, 1, cv::LINE_AA);
  for (const Box& b : boxes) {
    if (b.start >= max_s) break;
    const int x0 = x(b.start), x1 = x(std::min(b.end, max_s));
    if (b.unmatched) cv::rectangle(img, {x0, top}, {x1, top + kTierH - 1}, kUnmatched, cv::FILLED);
    else if (b.label.empty() || b.label == speech::kSilence || b.label == "sil")
      cv::rectangle(img, {x0, top}, {x1, top + kTierH - 1}, kSilence, cv::FILLED);
    cv::line(img, {x0, top}, {x0, top + kTierH - 1}, line, 1);
    int base = 0;
    const cv::Size size = cv::getTextSize(b.label, cv::FONT_HERSHEY_SIMPLEX, 0.38, 1, &base);
    if (size.width < x1 - x0 - 2)
      cv::putText(img, b.label, {(x0 + x1 - size.width) / 2, top + 18}, cv::FONT_HERSHEY_SIMPLEX, 0.38, kInk, 1,
                  cv::LINE_AA);
  }
  cv::line(img, {kLabelW, top + kTierH - 1}, {img.cols - 1, top + kTierH - 1}, kInk, 1);
}

}  // namespace

cv::Mat3b RenderAlignmentPicture(std::span<const int16_t> audio, const speech::Alignment& a,
                                 const AlignmentPictureOptions& options) {
  const double shown = std::min(options.max_seconds, static_cast<double>(audio.size()) / kRate);
  const int frames = std::max(1, static_cast<int>(std::ceil(shown * 100)));
  const int width = kLabelW + frames * kPxPerFrame;
  const int tiers = (a.from_text ? 1 : 0) + 1 + (options.visemes ? 1 : 0) + (options.reference ? 1 : 0);
  const int spec_top = kWaveH, tier_top = kWaveH + kSpecH + kAxisH;
  cv::Mat3b img(tier_top + tiers * kTierH + 4, width, cv::Vec3b(255, 255, 255));
  const auto x = [&](double t) { return kLabelW + static_cast<int>(std::lround(t * 100 * kPxPerFrame)); };

  // Waveform: each column's extremes, scaled to the loudest sample shown.
  const int mid = kWaveH / 2;
  int peak = 1;
  for (size_t s = 0; s < std::min(audio.size(), static_cast<size_t>(frames) * kHop); ++s)
    peak = std::max(peak, std::abs(static_cast<int>(audio[s])));
  for (int col = 0; col < frames * kPxPerFrame; ++col) {
    const size_t s0 = static_cast<size_t>(col) * kHop / kPxPerFrame, s1 = std::min(audio.size(), s0 + kHop / kPxPerFrame + 1);
    int lo = 0, hi = 0;
    for (size_t s = s0; s < s1; ++s) {
      lo = std::min<int>(lo, audio[s]);
      hi = std::max<int>(hi, audio[s]);
    }
    cv::line(img, {kLabelW + col, mid - hi * (mid - 2) / peak}, {kLabelW + col, mid - lo * (mid - 2) / peak}, kInk, 1);
  }
  cv::putText(img, "wave", {4, mid + 4}, cv::FONT_HERSHEY_SIMPLEX, 0.4, kInk, 1, cv::LINE_AA);

  // Spectrogram, 0-8 kHz.
  cv::Mat1b spec = Spectrogram(audio, frames), scaled;
  cv::resize(spec, scaled, {frames * kPxPerFrame, kSpecH}, 0, 0, cv::INTER_AREA);
  cv::Mat3b colour;
  cv::cvtColor(scaled, colour, cv::COLOR_GRAY2BGR);
  colour.copyTo(img(cv::Rect(kLabelW, spec_top, frames * kPxPerFrame, kSpecH)));
  cv::putText(img, "8 kHz", {4, spec_top + 12}, cv::FONT_HERSHEY_SIMPLEX, 0.4, kInk, 1, cv::LINE_AA);
  cv::putText(img, "0", {4, spec_top + kSpecH - 2}, cv::FONT_HERSHEY_SIMPLEX, 0.4, kInk, 1, cv::LINE_AA);
  // Phone boundaries through the spectrogram, word boundaries stronger.
  for (const speech::AlignedPhone& p : a.phones)
    if (p.start_s > 0 && p.start_s < shown)
      cv::line(img, {x(p.start_s), spec_top}, {x(p.start_s), spec_top + kSpecH - 1}, kPhoneLine, 1);
  for (const speech::AlignedWord& w : a.words)
    for (double t : {w.start_s, w.end_s})
      if (t > 0 && t < shown) cv::line(img, {x(t), spec_top}, {x(t), spec_top + kSpecH - 1}, kWordLine, 1);

  // Time axis, every 0.5 s.
  for (double t = 0; t <= shown + 1e-9; t += 0.5) {
    cv::line(img, {x(t), tier_top - kAxisH}, {x(t), tier_top - kAxisH + 4}, kInk, 1);
    char label[16];
    std::snprintf(label, sizeof label, "%.1f s", t);
    if (x(t) + 34 > width) break;
    cv::putText(img, label, {x(t) + 2, tier_top - 4}, cv::FONT_HERSHEY_SIMPLEX, 0.35, kInk, 1, cv::LINE_AA);
  }

  int top = tier_top;
  if (a.from_text) {
    std::vector<Box> words;
    double t = 0;
    for (const speech::AlignedWord& w : a.words) {
      if (w.start_s > t) words.push_back({t, w.start_s, ""});
      words.push_back({w.start_s, w.end_s, w.text, !w.matched});
      t = w.end_s;
    }
    DrawTier(img, top, "words", words, shown, kWordLine);
    top += kTierH;
  }
  std::vector<Box> phones, visemes;
  for (const speech::AlignedPhone& p : a.phones) {
    phones.push_back({p.start_s, p.end_s, p.phone});
    if (options.visemes) {
      const int c = options.visemes->ClassOf(p.phone);
      const std::string name = c >= 0 ? options.visemes->ClassName(c) : "";
      if (!visemes.empty() && visemes.back().label == name) visemes.back().end = p.end_s;
      else visemes.push_back({p.start_s, p.end_s, name});
    }
  }
  DrawTier(img, top, "phones", phones, shown, kPhoneLine);
  top += kTierH;
  if (options.visemes) {
    DrawTier(img, top, "visemes", visemes, shown, kPhoneLine);
    top += kTierH;
  }
  if (options.reference) {
    std::vector<Box> ref;
    for (const speech::Phone& p : *options.reference) ref.push_back({p.start_s, p.end_s, p.name});
    DrawTier(img, top, "reference", ref, shown, cv::Scalar(60, 160, 60));
  }
  return img;
}

Status WriteAlignmentPicture(const std::string& path, std::span<const int16_t> audio, const speech::Alignment& alignment,
                             const AlignmentPictureOptions& options) {
  io::AtomicFile file(path);
  if (!cv::imwrite(file.temp_path(), RenderAlignmentPicture(audio, alignment, options)))
    return Status::Error(path + ": cannot write the picture (expected a .png path in an existing directory)");
  return file.Commit();
}

}  // namespace articula::cli
