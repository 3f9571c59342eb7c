// Where a face's lips meet, per 2 mm column across the mouth, in head
// coordinates (mm, y down): the line a transfer cuts the target along.
//
// - From the fitted source: midway between the lowest point that rises as
//   the mouth opens (the upper lip) and the highest that falls (the lower
//   lip); where the source lost the lower lip (its slit, a shadow) the line
//   lies below the upper lip by the median half-gap where both are seen.
// - From the target's texture, where it has one: the middle of the lips'
//   dark band in each column (the vermilion is darker than the skin above
//   and below it), which also finds the corners the source did not reach.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "pipeline/core/mesh.h"

namespace articula::transfer {

struct LipLine {
  static constexpr float kBinMm = 2;
  float centre_x = 0;       // the face's midline (the nose tip's x)
  int first = 0, last = -1;  // the columns across the mouth
  std::vector<float> y;      // per column, NaN where unknown
  int from_texture = 0;      // columns placed by the target's texture
  float reach_mm = 10;       // how far above or below the line a vertex has a side

  int Column(float x) const;
  float ColumnX(int column) const;
  // -1: away from the mouth; 0: below the line (the lower lip); 1: above it.
  int Side(const Eigen::Vector3f& p) const;
  bool empty() const { return first > last; }
};

// `fitted`: the source's vertices on the target (head coordinates);
// `rise`: each one's vertical motion as the mouth opens (< 0: up).
LipLine LipLineFromSource(const std::vector<Eigen::Vector3f>& fitted, const std::vector<float>& rise, float centre_x);

struct LipTextureOptions {
  bool enabled = true;
  float search_mm = 8;       // the band is looked for this far above and below the source's line
  float skin_from_mm = 12;   // the skin's grey: from this far above and below ...
  float skin_to_mm = 20;     // ... to this far
  float min_contrast = 15;   // grey levels between skin and lips for a band to count
  float min_band_mm = 3, max_band_mm = 30;
  float median_mm = 1.5;     // the grey profile's running median: this far up and down
  float outlier_mm = 1.5;    // a column this far from the first smooth fit is left out of the second
  float gap_mm = 4;          // a bright gap this short inside the band (a marker, a highlight) does not end it
  int max_extend = 6;        // columns the band may carry the line beyond the source's mouth, each side
};

// Moves each column of `line` to the middle of the target's dark lip band
// where one is found; `target_head`: the target in head coordinates with a
// grey value per vertex (nothing changes without one).
void RefineLipLineOnTexture(const Mesh& target_head, const LipTextureOptions& options, LipLine* line);

}  // namespace articula::transfer
