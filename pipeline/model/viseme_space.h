// A viseme space: the reference face, the mouth-weighted PCA of its
// registered shapes (and optionally textures), one cluster per phone, and
// every training frame's coordinates. What `articula train` learns and
// writes (viseme_space_file.h), and what articulad projects live frames into.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "articula/registration.pb.h"
#include "pipeline/model/lip_gap.h"
#include "pipeline/model/phone_clusters.h"
#include "pipeline/model/weighted_pca.h"

namespace articula::model {

struct SpaceFrame {
  uint32_t session = 0;        // into the provenance's session list
  uint64_t frame_index = 0;
  int64_t time_ns = 0;
  std::string phone;
  uint32_t occurrence = 0;
  bool pca_sample = false, core = false;
  Eigen::VectorXf coordinates, texture_coordinates;
  double lip_gap_mm = 0;
};

struct VisemeSpace {
  proto::RegistrationReference reference;  // every reference vertex
  proto::RegistrationCrop crop;            // the common crop of all training files
  std::vector<uint32_t> vertices;          // shape vertex -> reference vertex (inside the crop)
  std::vector<float> vertex_weights;       // per shape vertex
  std::vector<uint32_t> faces;             // 3 per face, into the shape vertices
  std::string weights_source;              // "mouth", "none" or a file
  LipVertices lips;
  WeightedPca shape;                       // d = 3 m
  std::vector<double> plain_variance_share;  // the unweighted PCA's, for comparison
  std::optional<WeightedPca> texture;      // d = m
  std::vector<PhoneCluster> clusters;
  std::vector<std::string> cluster_visemes;  // per cluster: its viseme class name
  std::vector<SpaceFrame> frames;
  std::vector<std::string> sessions;
  std::map<std::string, std::string> provenance;  // options, counts, date

  int components() const { return static_cast<int>(shape.components.cols()); }
  size_t shape_vertices() const { return vertices.size(); }
};

// A registered frame's shape vector (`shape` and `vertex_valid` of
// proto::RegisteredFrame, reference head frame) on the space's vertices;
// vertices that found no surface take the mean's value (they add nothing
// to the coordinates). Returns how many did.
int ShapeVectorOf(const VisemeSpace& space, const std::string& shape_bytes, const std::string& valid_bytes,
                  Eigen::VectorXf* x);

// The face at `coordinates`: mean + components * coordinates, per shape vertex.
std::vector<Eigen::Vector3f> FaceAt(const VisemeSpace& space, const Eigen::VectorXf& coordinates);
// The same as OpenCV points, as the mesh renderer and the glTF writer take them.
std::vector<cv::Vec3f> FacePointsAt(const VisemeSpace& space, const Eigen::VectorXf& coordinates);

struct NearestPhone {
  int cluster = -1;
  double distance = 0;  // Euclidean, in units of each component's standard deviation
};
// The cluster whose core mean is nearest (whitened coordinates).
NearestPhone NearestCluster(const VisemeSpace& space, const Eigen::VectorXf& coordinates);

}  // namespace articula::model
