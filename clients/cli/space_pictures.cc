#include "clients/cli/space_pictures.h"

#include <algorithm>
#include <cstring>
#include <cmath>
#include <cstdio>
#include <map>

#include "clients/cli/picture_files.h"
#include "pipeline/io/mesh_picture.h"
#include "pipeline/io/plot_picture.h"

namespace articula::cli {

namespace {

// The box of the faces moved by 3 standard deviations: the mean's, widened.
cv::Rect2d PaddedBox(const std::vector<cv::Vec3f>& v) {
  const cv::Rect2d b = io::MeshBox(v);
  const double pad = 0.08 * std::max(b.width, b.height);
  return {b.x - pad, b.y - pad, b.width + 2 * pad, b.height + 2 * pad};
}

std::string Sd(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%+.0f sd", s);
  return buf;
}

}  // namespace

Expected<std::vector<std::string>> WriteSpacePictures(const model::VisemeSpace& space, const std::string& dir) {
  const int k = space.components();
  const Eigen::VectorXf zero = Eigen::VectorXf::Zero(k);
  const std::vector<cv::Vec3f> mean = model::FacePointsAt(space, zero);
  io::MeshView view;
  view.width = 300;
  view.height = 340;
  view.box_mm = PaddedBox(mean);
  std::vector<Picture> pictures;
  const auto add = [&](const std::string& name, cv::Mat3b image) { pictures.push_back({name, std::move(image)}); };

  {  // The reference head: all its vertices, its grey as the tint.
    const proto::RegistrationReference& r = space.reference;
    const float* v = reinterpret_cast<const float*>(r.vertices().data());
    std::vector<cv::Vec3f> vertices(r.vertex_count());
    std::vector<cv::Vec3b> tint(r.vertex_count(), cv::Vec3b(200, 200, 200));
    for (uint32_t i = 0; i < r.vertex_count(); ++i) {
      vertices[i] = {v[3 * i], v[3 * i + 1], v[3 * i + 2]};
      if (i < r.grey().size()) {
        const uint8_t g = static_cast<uint8_t>(r.grey()[i]);
        tint[i] = {g, g, g};
      }
    }
    std::vector<uint32_t> faces(r.faces().size() / 4);
    std::memcpy(faces.data(), r.faces().data(), faces.size() * 4);
    io::MeshView big;
    big.box_mm = PaddedBox(vertices);
    add("reference.png", io::Gallery({io::RenderMesh(vertices, faces, big, tint)},
                                     {"reference: " + r.session() + " 3D frame " + std::to_string(r.frame_index())}, 1));
  }

  {  // Components 1-4 at -3, 0, +3 standard deviations, tinted red where they move the face most.
    std::vector<cv::Mat3b> tiles;
    std::vector<std::string> captions;
    for (int j = 0; j < std::min(4, k); ++j) {
      const float sd = static_cast<float>(std::sqrt(space.shape.variance[j]));
      float largest = 1e-6f;
      for (size_t i = 0; i < space.vertices.size(); ++i)
        largest = std::max(largest, 3 * sd * space.shape.components.col(j).segment<3>(static_cast<Eigen::Index>(3 * i)).norm());
      for (double s : {-3.0, 0.0, 3.0}) {
        Eigen::VectorXf a = zero;
        a[j] = static_cast<float>(s) * sd;
        std::vector<cv::Vec3b> tint(space.vertices.size());
        for (size_t i = 0; i < tint.size(); ++i) {
          const float moved = std::abs(a[j]) * space.shape.components.col(j).segment<3>(static_cast<Eigen::Index>(3 * i)).norm();
          const float t = std::min(1.0f, moved / largest);
          tint[i] = cv::Vec3b(static_cast<uint8_t>(150 * (1 - t) + 40 * t), static_cast<uint8_t>(180 * (1 - t) + 40 * t),
                              static_cast<uint8_t>(225 * (1 - t) + 230 * t));
        }
        tiles.push_back(io::RenderMesh(model::FacePointsAt(space, a), space.faces, view, tint));
        char moved[48];
        std::snprintf(moved, sizeof moved, " (red: %.1f mm)", largest);
        captions.push_back("component " + std::to_string(j + 1) + " " + (s == 0 ? "mean" : Sd(s) + moved));
      }
    }
    add("components.png", io::Gallery(tiles, captions, 3));
  }

  {  // Per phone: mean and core faces side by side.
    std::vector<size_t> by_name(space.clusters.size());
    for (size_t c = 0; c < by_name.size(); ++c) by_name[c] = c;
    std::sort(by_name.begin(), by_name.end(),
              [&](size_t a, size_t b) { return space.clusters[a].phone < space.clusters[b].phone; });
    std::vector<cv::Mat3b> tiles;
    std::vector<std::string> captions;
    io::MeshView small = view;
    small.width = 200;
    small.height = 226;
    for (size_t c : by_name) {
      const model::PhoneCluster& cl = space.clusters[c];
      char gap[64];
      std::snprintf(gap, sizeof gap, " %.1f mm", cl.aperture_mean_mm);
      tiles.push_back(io::RenderMesh(model::FacePointsAt(space, cl.mean.cast<float>()), space.faces, small));
      captions.push_back(cl.phone + " mean" + gap);
      std::snprintf(gap, sizeof gap, " %.1f mm", cl.core_aperture_mean_mm);
      tiles.push_back(io::RenderMesh(model::FacePointsAt(space, cl.core_mean.cast<float>()), space.faces, small));
      captions.push_back(cl.phone + " core" + gap);
    }
    if (!tiles.empty()) add("phones.png", io::Gallery(tiles, captions, 10));
  }

  {  // Explained variance, weighted and plain.
    const int shown = std::min(k, 20);
    io::Series weighted{"mouth-weighted PCA (" + space.weights_source + ")", {}, cv::Scalar(60, 120, 230)};
    io::Series plain{"plain PCA", {}, cv::Scalar(200, 160, 60)};
    for (int j = 0; j < shown; ++j) {
      weighted.values.push_back(100 * space.shape.variance[j] / space.shape.total_weighted_variance);
      if (j < static_cast<int>(space.plain_variance_share.size())) plain.values.push_back(100 * space.plain_variance_share[static_cast<size_t>(j)]);
    }
    add("variance.png", io::BarChart({weighted, plain}, "share of the variance per component", "component",
                                     "% of the (weighted) variance"));
  }

  {  // The weight map.
    io::MeshView big;
    big.box_mm = view.box_mm;
    add("weights.png", io::Gallery({io::RenderMesh(mean, space.faces, big, io::ColourRamp(space.vertex_weights, 0, 1))},
                                   {"PCA weights (" + space.weights_source + "): blue 0, red 1"}, 1));
  }

  if (k >= 2) {  // The frames over components 1 and 2, by viseme class.
    std::vector<std::string> classes;
    std::map<std::string, int> class_of;
    std::map<std::string, std::string> viseme_of_phone;
    for (size_t c = 0; c < space.clusters.size(); ++c)
      viseme_of_phone[space.clusters[c].phone] = c < space.cluster_visemes.size() ? space.cluster_visemes[c] : "";
    std::vector<io::ScatterPoint> points;
    for (const model::SpaceFrame& f : space.frames) {
      const std::string& v = viseme_of_phone[f.phone];
      auto [it, fresh] = class_of.emplace(v, static_cast<int>(classes.size()));
      if (fresh) classes.push_back(v);
      points.push_back({f.coordinates[0], f.coordinates[1], it->second});
    }
    add("scatter.png", io::ScatterPlot(points, classes, "training frames by viseme class", "component 1",
                                       "component 2", {1000, 760}));
  }

  return WritePictures(dir, pictures);
}

}  // namespace articula::cli
