#include "pipeline/transfer/lip_line.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/QR>

namespace articula::transfer {

namespace {

constexpr int kColumns = 50;  // 100 mm across, centred on the midline
const float kNaN = std::numeric_limits<float>::quiet_NaN();

float Median(std::vector<float> v) {
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

}  // namespace

int LipLine::Column(float x) const { return static_cast<int>(std::floor((x - centre_x) / kBinMm)) + kColumns / 2; }

float LipLine::ColumnX(int column) const { return centre_x + (static_cast<float>(column - kColumns / 2) + 0.5f) * kBinMm; }

int LipLine::Side(const Eigen::Vector3f& p) const {
  const int b = Column(p.x());
  if (b < first || b > last) return -1;
  const float line = y[static_cast<size_t>(b)];
  if (std::isnan(line) || std::abs(p.y() - line) > reach_mm) return -1;
  return p.y() < line ? 1 : 0;
}

LipLine LipLineFromSource(const std::vector<Eigen::Vector3f>& fitted, const std::vector<float>& rise, float centre_x) {
  LipLine line;
  line.centre_x = centre_x;
  line.y.assign(kColumns, kNaN);
  std::vector<float> upper_low(kColumns, -1e9f), lower_high(kColumns, 1e9f);
  for (size_t i = 0; i < fitted.size(); ++i) {
    const int b = line.Column(fitted[i].x());
    if (b >= 0 && b < kColumns && rise[i] < -0.5f)
      upper_low[static_cast<size_t>(b)] = std::max(upper_low[static_cast<size_t>(b)], fitted[i].y());
  }
  for (size_t i = 0; i < fitted.size(); ++i) {
    const int b = line.Column(fitted[i].x());
    if (b < 0 || b >= kColumns || rise[i] <= 0.5f) continue;
    const float y = fitted[i].y();
    if (y > upper_low[static_cast<size_t>(b)] - 3) lower_high[static_cast<size_t>(b)] = std::min(lower_high[static_cast<size_t>(b)], y);
  }
  std::vector<float> offsets;
  int first = kColumns, last = -1;
  const auto both = [&](size_t b) { return lower_high[b] < 1e8f && lower_high[b] - upper_low[b] < 12; };
  for (int b = 0; b < kColumns; ++b) {
    const size_t i = static_cast<size_t>(b);
    if (upper_low[i] < -1e8f) continue;
    first = std::min(first, b);
    last = std::max(last, b);
    if (both(i)) offsets.push_back(0.5f * (lower_high[i] - upper_low[i]));
  }
  if (first > last) return line;
  const float offset = offsets.empty() ? 2 : Median(offsets);
  for (int b = first; b <= last; ++b) {
    const size_t i = static_cast<size_t>(b);
    if (upper_low[i] < -1e8f) continue;
    line.y[i] = both(i) ? 0.5f * (upper_low[i] + lower_high[i]) : upper_low[i] + offset;
  }
  for (int b = first + 1; b < last; ++b)  // gaps inside the mouth: linear between neighbours
    if (std::isnan(line.y[static_cast<size_t>(b)])) {
      const int l = b - 1;
      int r = b + 1;
      while (r < last && std::isnan(line.y[static_cast<size_t>(r)])) ++r;
      line.y[static_cast<size_t>(b)] = line.y[static_cast<size_t>(l)] + (line.y[static_cast<size_t>(r)] - line.y[static_cast<size_t>(l)]) *
                                                                        static_cast<float>(b - l) / static_cast<float>(r - l);
    }
  // The corners: the line carried on flat for 4 mm each side.
  for (int e = 1; e <= 2; ++e) {
    if (first - e >= 0) line.y[static_cast<size_t>(first - e)] = line.y[static_cast<size_t>(first)];
    if (last + e < kColumns) line.y[static_cast<size_t>(last + e)] = line.y[static_cast<size_t>(last)];
  }
  line.first = std::max(0, first - 2);
  line.last = std::min(kColumns - 1, last + 2);
  return line;
}

void RefineLipLineOnTexture(const Mesh& target_head, const LipTextureOptions& options, LipLine* line) {
  if (!options.enabled || line->empty() || target_head.grey.size() != target_head.vertices_mm.size()) return;
  // The front surface only, per column (not the inside of the mouth or the
  // back of the head behind it): within 6 mm of the foremost point of its
  // 1 mm cell of height.
  std::vector<std::vector<uint32_t>> column(kColumns);
  for (size_t v = 0; v < target_head.vertices_mm.size(); ++v) {
    const Eigen::Vector3f& p = target_head.vertices_mm[v];
    const int b = line->Column(p.x());
    for (int c = b - 1; c <= b + 1; ++c)  // each column's profile from 4 mm across, for samples enough
      if (c >= 0 && c < kColumns && std::abs(p.x() - line->ColumnX(c)) <= LipLine::kBinMm)
        column[static_cast<size_t>(c)].push_back(static_cast<uint32_t>(v));
  }
  std::vector<float> height_of(kColumns, 0);
  const auto band_at = [&](int b, float y0, float* middle) {
    const float span = options.skin_to_mm;
    std::vector<float> front(static_cast<size_t>(2 * span) + 2, std::numeric_limits<float>::infinity());
    const auto cell = [&](float y) { return static_cast<size_t>(std::clamp(y - (y0 - span), 0.0f, 2 * span + 1)); };
    for (uint32_t v : column[static_cast<size_t>(b)]) {
      const Eigen::Vector3f& p = target_head.vertices_mm[v];
      if (std::abs(p.y() - y0) <= span) front[cell(p.y())] = std::min(front[cell(p.y())], p.z());
    }
    std::vector<std::pair<float, float>> profile;  // (y, grey) on the front surface
    std::vector<float> skin;
    for (uint32_t v : column[static_cast<size_t>(b)]) {
      const Eigen::Vector3f& p = target_head.vertices_mm[v];
      const float d = std::abs(p.y() - y0);
      if (d > span || p.z() > front[cell(p.y())] + 6) continue;
      const float g = target_head.grey[v];
      if (d >= options.skin_from_mm) skin.push_back(g);
      profile.emplace_back(p.y(), g);
    }
    if (skin.size() < 4 || profile.size() < 5) return false;
    std::sort(profile.begin(), profile.end());
    std::vector<float> smooth(profile.size());
    // A running median over 3 mm of height: a marker or a highlight inside
    // the band does not end it.
    for (size_t i = 0, lo = 0, hi = 0; i < profile.size(); ++i) {
      while (profile[lo].first < profile[i].first - options.median_mm) ++lo;
      while (hi + 1 < profile.size() && profile[hi + 1].first <= profile[i].first + options.median_mm) ++hi;
      std::vector<float> w;
      for (size_t q = lo; q <= hi; ++q) w.push_back(profile[q].second);
      smooth[i] = Median(w);
    }
    size_t darkest = profile.size();
    for (size_t i = 0; i < profile.size(); ++i)
      if (std::abs(profile[i].first - y0) <= options.search_mm && (darkest == profile.size() || smooth[i] < smooth[darkest])) darkest = i;
    if (darkest == profile.size()) return false;
    const float skin_grey = Median(skin), lip = smooth[darkest];
    if (skin_grey - lip < options.min_contrast) return false;
    const float threshold = lip + 0.5f * (skin_grey - lip);
    size_t top = darkest, bottom = darkest;
    // The band goes on through bright gaps shorter than gap_mm (markers, highlights).
    for (size_t i = top; i-- > 0 && profile[top].first - profile[i].first <= options.gap_mm;)
      if (smooth[i] < threshold) top = i;
    for (size_t i = bottom + 1; i < profile.size() && profile[i].first - profile[bottom].first <= options.gap_mm; ++i)
      if (smooth[i] < threshold) bottom = i;
    if (top == 0 || bottom + 1 == profile.size()) return false;  // no skin seen on one side
    const auto crossing = [&](size_t dark, size_t bright) {
      const float t = (threshold - smooth[dark]) / std::max(1e-3f, smooth[bright] - smooth[dark]);
      return profile[dark].first + t * (profile[bright].first - profile[dark].first);
    };
    const float y_top = crossing(top, top - 1), y_bottom = crossing(bottom, bottom + 1);
    const float height = y_bottom - y_top;
    if (height < options.min_band_mm || height > options.max_band_mm) return false;
    *middle = 0.5f * (y_top + y_bottom);
    height_of[static_cast<size_t>(b)] = height;
    return true;
  };
  std::vector<bool> textured(kColumns, false);
  for (int b = line->first; b <= line->last; ++b) {
    float& y = line->y[static_cast<size_t>(b)];
    float middle;
    if (!std::isnan(y) && band_at(b, y, &middle)) {
      y = middle;
      textured[static_cast<size_t>(b)] = true;
      ++line->from_texture;
    }
  }
  // Beyond the source's mouth, while the band goes on (the corners).
  for (int e = 0; e < options.max_extend && line->first > 0; ++e) {
    float middle;
    if (!band_at(line->first - 1, line->y[static_cast<size_t>(line->first)], &middle)) break;
    line->y[static_cast<size_t>(--line->first)] = middle;
    textured[static_cast<size_t>(line->first)] = true;
    ++line->from_texture;
  }
  for (int e = 0; e < options.max_extend && line->last + 1 < kColumns; ++e) {
    float middle;
    if (!band_at(line->last + 1, line->y[static_cast<size_t>(line->last)], &middle)) break;
    line->y[static_cast<size_t>(++line->last)] = middle;
    textured[static_cast<size_t>(line->last)] = true;
    ++line->from_texture;
  }
  // One smooth line through the bands' middles: each middle is good to
  // about a vertex spacing, and a vertex on the wrong side of the line moves
  // with the wrong lip. The line is y = c0 + c2 u^2, u across the mouth from
  // the midline: symmetric, as a face's lips are (the mirror fill assumes
  // the same), refitted without outliers.
  const float half = std::max(std::abs(line->ColumnX(line->first) - line->centre_x), std::abs(line->ColumnX(line->last) - line->centre_x));
  // Where the band is thin (towards the corners) its middle is poorly
  // placed: the fit takes the columns at least half as tall as the tallest.
  const float tallest = *std::max_element(height_of.begin(), height_of.end());
  std::vector<int> used;
  for (int b = line->first; b <= line->last; ++b)
    if (textured[static_cast<size_t>(b)] && height_of[static_cast<size_t>(b)] >= 0.5f * tallest) used.push_back(b);
  constexpr int kTerms = 2;
  if (used.size() < 2 * kTerms) return;
  Eigen::VectorXd coefficients;
  for (int round = 0; round < 2; ++round) {
    Eigen::MatrixXd a(static_cast<Eigen::Index>(used.size()), kTerms);
    Eigen::VectorXd rhs(a.rows());
    for (size_t i = 0; i < used.size(); ++i) {
      const double u = (line->ColumnX(used[i]) - line->centre_x) / half;
      for (int p = 0; p < kTerms; ++p) a(static_cast<Eigen::Index>(i), p) = std::pow(u, 2 * p);
      rhs[static_cast<Eigen::Index>(i)] = line->y[static_cast<size_t>(used[i])];
    }
    coefficients = a.colPivHouseholderQr().solve(rhs);
    if (round == 1) break;
    const Eigen::VectorXd residual = (a * coefficients - rhs).cwiseAbs();
    std::vector<int> kept;
    for (size_t i = 0; i < used.size(); ++i)
      if (residual[static_cast<Eigen::Index>(i)] <= options.outlier_mm) kept.push_back(used[i]);
    if (kept.size() < 2 * kTerms) break;
    used = kept;
  }
  for (int b = line->first; b <= line->last; ++b) {
    const double u = (line->ColumnX(b) - line->centre_x) / half;
    double y = 0;
    for (int p = kTerms - 1; p >= 0; --p) y = y * u * u + coefficients[p];
    line->y[static_cast<size_t>(b)] = static_cast<float>(y);
  }
}

}  // namespace articula::transfer
