// Registered frames projected into a viseme space one at a time, as
// articulad does for every live frame (its "viseme" topic): the frame's
// shape on the space's vertices, its coordinates a = dual (x - mean), the
// nearest phone cluster and the whitened distance to it. The same numbers
// as ShapeVectorOf, model::Project and NearestCluster (viseme_space.h) on
// the frame's proto::RegisteredFrame, but read straight from the
// registration's float arrays (no bytes built), with everything that does
// not depend on the frame taken once in Create, and no allocation per frame.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "articula/registration.pb.h"
#include "pipeline/core/status.h"
#include "pipeline/model/viseme_space.h"

namespace articula::model {

struct VisemeProjection {
  Eigen::VectorXf coordinates;  // k
  int cluster = -1;             // nearest phone cluster; -1: the space has none
  double distance = 0;          // to its core mean, in standard deviations per component (NearestCluster)
  int missing_vertices = 0;     // shape vertices without surface in the frame: they took the mean
};

class VisemeProjector {
 public:
  // Copies what projecting needs (the dual basis, the mean, the shape
  // vertices, the clusters' core means and names); the space may go.
  // Fails when the space's arrays do not fit each other.
  static Expected<VisemeProjector> Create(const VisemeSpace& space);

  // One registered frame: `shape` 3 n floats (x y z per reference vertex,
  // reference head frame, mm), `valid` n bytes (1: the vertex found
  // surface), n the reference's vertex count. A vertex not valid, or not
  // finite, takes the mean's value (ShapeVectorOf). `out->coordinates` is
  // sized on the first call; later calls allocate nothing. Fails (without
  // touching `out`) when n is not the space's reference vertex count.
  Status Project(const float* shape, const uint8_t* valid, size_t n, VisemeProjection* out);

  int components() const { return static_cast<int>(dual_.rows()); }
  size_t shape_vertices() const { return vertices_.size(); }
  size_t reference_vertices() const { return reference_vertices_; }
  size_t clusters() const { return phones_.size(); }
  const std::string& phone(int cluster) const { return phones_[static_cast<size_t>(cluster)]; }
  const std::string& viseme(int cluster) const { return visemes_[static_cast<size_t>(cluster)]; }

 private:
  VisemeProjector() = default;
  std::vector<uint32_t> vertices_;  // shape vertex -> reference vertex
  size_t reference_vertices_ = 0;
  Eigen::VectorXf mean_;            // 3 m
  Eigen::MatrixXf dual_;            // k x 3 m
  Eigen::VectorXf centred_;         // 3 m: the frame's x - mean, reused
  std::vector<double> sd_;          // k: each component's standard deviation, as NearestCluster takes it
  Eigen::MatrixXd centres_;         // k x clusters: the core means
  std::vector<std::string> phones_, visemes_;
};

// How two registration references differ as faces, or empty when they are
// the same one: the same vertex count and every vertex within tolerance_mm
// (each coordinate, reference head frame). 0.01 mm is 20 times below
// registration's median error; the same reference frame sampled on the
// 0.5 and the 1 mm grid differs by under 2e-4 mm. Names the first
// difference: the counts, or the vertex farthest apart and by how much.
std::string ReferenceDifference(const proto::RegistrationReference& a, const proto::RegistrationReference& b,
                                double tolerance_mm = 0.01);

}  // namespace articula::model
