#include "pipeline/model/space_gltf.h"

#include <algorithm>
#include <cmath>

#include "pipeline/io/gltf_morph.h"

namespace articula::model {

namespace {

io::MorphMesh SpaceMesh(const VisemeSpace& space, int components) {
  io::MorphMesh mesh;
  mesh.name = "viseme space mean face";
  const size_t m = space.vertices.size();
  const Eigen::VectorXf& mean = space.shape.mean;
  mesh.vertices.resize(m);
  for (size_t i = 0; i < m; ++i) {
    const Eigen::Index j = static_cast<Eigen::Index>(3 * i);
    mesh.vertices[i] = {mean[j], mean[j + 1], mean[j + 2]};
  }
  mesh.faces = space.faces;
  const std::string& grey = space.reference.grey();
  if (!grey.empty() && grey.size() == space.reference.vertex_count())
    for (uint32_t v : space.vertices) mesh.grey.push_back(static_cast<uint8_t>(grey[v]));
  for (int c = 0; c < std::min(components, space.components()); ++c) {
    io::MorphTarget t;
    t.name = "component " + std::to_string(c + 1) + " (1 sd)";
    const float sd = static_cast<float>(std::sqrt(space.shape.variance[c]));
    t.displacements.resize(m);
    for (size_t i = 0; i < m; ++i) {
      const Eigen::Vector3f u = space.shape.components.col(c).segment<3>(static_cast<Eigen::Index>(3 * i)) * sd;
      t.displacements[i] = {u.x(), u.y(), u.z()};
    }
    mesh.targets.push_back(std::move(t));
  }
  return mesh;
}

}  // namespace

Status WriteSpaceGltf(const VisemeSpace& space, const std::string& path, int components) {
  return io::WriteMorphGlb(SpaceMesh(space, components), path);
}

Status WriteAnimatedGltf(const VisemeSpace& space, const Eigen::MatrixXf& coordinates, double fps,
                         const std::string& path) {
  const int k = space.components();
  io::MorphMesh mesh = SpaceMesh(space, k);
  mesh.name = "animated face";
  io::MorphAnimation anim;
  anim.name = "speech";
  for (Eigen::Index f = 0; f < coordinates.cols(); ++f) {
    anim.times_s.push_back(static_cast<float>(static_cast<double>(f) / fps));
    for (int c = 0; c < k; ++c)
      anim.weights.push_back(coordinates(c, f) / static_cast<float>(std::sqrt(space.shape.variance[c])));
  }
  mesh.animation = std::move(anim);
  return io::WriteMorphGlb(mesh, path);
}

}  // namespace articula::model
