// A head model's neutral face as a triangle mesh of its own: jittered
// samples of the skin and lips (the eye openings left out, the closed lips
// one connected surface across the mouth line), Delaunay-triangulated in
// material coordinates (OpenCV's Subdiv2D), so its topology has nothing to
// do with a registration reference's grid. Each vertex keeps the material
// point it samples: the truth of where it goes when the head articulates
// (HeadModel::SkinToHead). What `articula simulate --export-neutral` writes
// for articulation transfer's second person.
#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "pipeline/core/mesh.h"
#include "pipeline/core/status.h"
#include "pipeline/sim/head_model.h"

namespace articula::sim {

struct NeutralMeshOptions {
  double spacing_mm = 1.6;   // between samples (about 7,800 vertices on the default face)
  double jitter = 0.35;      // of the spacing, each sample moved at random
  uint32_t seed = 7;
  double margin = 0.93;      // of the face's ellipse (r^2) kept: the rim, where the depth runs away, is cut
  bool IsValid(std::string* error) const;
};

struct NeutralMesh {
  Mesh mesh;                          // head coordinates (mm; x right, y down, z away from the camera)
  std::vector<cv::Vec2d> material;    // per vertex
};

Expected<NeutralMesh> MakeNeutralMesh(const HeadModel& head, const NeutralMeshOptions& options = {});

// Head coordinates to a face-model template's convention: metres, y up,
// facing +z (a half turn about x), and back.
Eigen::Vector3f HeadToTemplate(const Eigen::Vector3f& head_mm);
Eigen::Vector3f TemplateToHead(const Eigen::Vector3f& template_m);

}  // namespace articula::sim
