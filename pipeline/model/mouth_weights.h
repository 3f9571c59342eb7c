// The mouth-weighted PCA's default weights: 1 over the mouth region (an
// ellipse around the reference's mouth markers, widened by a margin),
// falling off smoothly outside it as a Gaussian of the distance, down to a
// small floor over the rest of the face, so the blink and the brows barely
// steer the components while the components still move them.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "pipeline/core/status.h"

namespace articula::model {

struct MouthWeightOptions {
  double margin_mm = 6;    // the ellipse reaches this far beyond the outermost mouth markers
  double falloff_mm = 10;  // Gaussian sigma of the fall-off outside it
  double floor = 0.05;     // the weight far from the mouth (its variance counts floor^2)
  bool IsValid(std::string* error) const;
};

// `vertices`: the shape vertices (reference head frame, mm; y down the
// face); `mouth_markers`: the reference's markers that ring the mouth.
// Fails with fewer than 3 mouth markers.
Expected<std::vector<float>> MouthWeights(const std::vector<Eigen::Vector3f>& vertices,
                                          const std::vector<Eigen::Vector3d>& mouth_markers,
                                          const MouthWeightOptions& options = {});

// Weights read from a text file: one positive number per reference vertex,
// in the reference's vertex order ('#' starts a comment). The error names
// the file and the line.
Expected<std::vector<float>> ReadVertexWeights(const std::string& path, size_t reference_vertices);

}  // namespace articula::model
