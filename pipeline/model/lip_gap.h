// How far the lips are apart, measured on a registered face without any
// ground truth: the distance between the vertices under the central upper
// and lower lip markers, less that distance on the reference. Near 0 with
// the lips as in the reference (closed, on a neutral reference), negative
// when pressed together, the opening in mm when apart. It ranks the frames
// of a closure (/p b m/) to find the one where the lips meet.
#pragma once

#include <vector>

#include <Eigen/Core>

namespace articula::model {

struct LipVertices {
  int upper = -1, lower = -1;  // shape vertices; -1: none found
  double reference_distance_mm = 0;
  bool found() const { return upper >= 0 && lower >= 0; }
};

// The mouth markers' centroid splits them into upper and lower; the marker
// nearest the centre line (smallest |x - centroid x|) on each side names
// its nearest shape vertex.
LipVertices FindLipVertices(const std::vector<Eigen::Vector3f>& vertices,
                            const std::vector<Eigen::Vector3d>& mouth_markers);

// `shape`: a shape vector (x, y, z per shape vertex). 0 when not found.
double LipGapMm(const LipVertices& lips, const Eigen::VectorXf& shape);

}  // namespace articula::model
