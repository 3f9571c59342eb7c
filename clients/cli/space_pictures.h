// `articula train --pictures DIR`: the viseme space shown as the paper's
// figures and more. Every picture is a PNG in DIR:
// - reference.png: the reference head, shaded, its grey texture as tint;
// - components.png: the mean face moved by -3, 0 and +3 standard deviations
//   along components 1-4 (the paper's Fig. 5);
// - phones.png: per phone its mean face beside its core face (Fig. 6);
// - variance.png: each component's share of the variance, mouth-weighted
//   and plain PCA side by side;
// - weights.png: the PCA weight map on the face;
// - scatter.png: the training frames over components 1 and 2, coloured by
//   viseme class.
// All are written, or none (the directory is created if need be).
#pragma once

#include <string>
#include <vector>

#include "pipeline/core/status.h"
#include "pipeline/model/viseme_space.h"

namespace articula::cli {

// The names of the pictures written, in the order above.
Expected<std::vector<std::string>> WriteSpacePictures(const model::VisemeSpace& space, const std::string& dir);

}  // namespace articula::cli
