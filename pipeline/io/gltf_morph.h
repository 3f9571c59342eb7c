// A triangle mesh with morph targets as binary glTF 2.0 (.glb), the container
// for `articula train --gltf`: a viseme space's mean face with its principal
// components as morph targets, which Blender and three.js show as sliders.
// Optionally with the targets' weights animated over time (`articula
// animate`: a talking face), which both play back.
//
// Written in glTF's frame: metres, y up, +z toward the viewer. A point in
// camera coordinates (mm, x right, y down, z away) becomes
//   gltf = float(1e-3 * (x, -y, -z))   (computed in double)
// and so does each displacement. The flip is a rotation of 180 degrees about
// x, so triangles counter-clockwise seen from the camera (pipeline/core/
// mesh.h) stay counter-clockwise seen from the glTF viewer: front faces.
// docs/FORMATS.md, "Morph meshes", lists what the file holds.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "pipeline/core/status.h"

namespace articula::io {

struct MorphTarget {
  std::string name;                        // shown as the slider's name
  std::vector<cv::Vec3f> displacements;    // #V, mm, camera coordinates
};

// The morph weights over time: one glTF animation of the mesh node's
// "weights", linear between keys (Blender imports it as a shape-key action,
// three.js as an AnimationClip).
struct MorphAnimation {
  std::string name;                        // e.g. "speech"; empty: none
  std::vector<float> times_s;              // #K key times, s, >= 0, strictly increasing
  std::vector<float> weights;              // #K x #targets, key-major: weights[k * #targets + t]
                                           // is target t's weight at key k
};

struct MorphMesh {
  std::vector<cv::Vec3f> vertices;         // #V, mm, camera coordinates (x right, y down, z away)
  std::vector<uint32_t> faces;             // 3 #F vertex indices, counter-clockwise seen from the camera
  std::vector<uint8_t> grey;               // #V grey values 0-255 -> COLOR_0, or empty: none
  std::vector<MorphTarget> targets;        // each with #V displacements
  std::string name;                        // the node's and the mesh's name
  std::optional<MorphAnimation> animation; // none: a still mesh (no "animations" in the file)
};

// Writes the mesh to path atomically (nothing is left behind on error).
// Errors name the path and what is wrong: no vertices or no triangles, a
// face count not a multiple of 3, a face index out of range, grey or a
// target of the wrong size, a non-finite coordinate, a path not writable;
// and an animation without targets or keys, with times negative,
// non-finite or not strictly increasing, with weights not #K x #targets or
// not finite.
Status WriteMorphGlb(const MorphMesh& mesh, const std::string& path);

}  // namespace articula::io
