// `articula train --gltf SPACE.glb`: the viseme space's mean face with its
// first components as glTF morph targets (pipeline/io/gltf_morph.h). Target
// j moves the mean by one standard deviation of component j, so a slider
// at 3 is the +3 sd face of components.png.
#pragma once

#include <string>

#include "pipeline/core/status.h"
#include "pipeline/model/viseme_space.h"

namespace articula::model {

Status WriteSpaceGltf(const VisemeSpace& space, const std::string& path, int components);

// The same with every component as a target and the weights animated:
// frame f of `coordinates` (k x frames) at time f / fps, each weight the
// coordinate in standard deviations (`articula animate`).
Status WriteAnimatedGltf(const VisemeSpace& space, const Eigen::MatrixXf& coordinates, double fps,
                         const std::string& path);

}  // namespace articula::model
