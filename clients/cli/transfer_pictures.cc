#include "clients/cli/transfer_pictures.h"

#include <algorithm>

#include "clients/cli/picture_files.h"
#include "pipeline/io/mesh_picture.h"

namespace articula::cli {

namespace {

// Per space vertex its reference grey as a BGR tint, its median brought to
// 200 (a capture's texture is darker than a template's).
std::vector<cv::Vec3b> GreyTint(const model::VisemeSpace& space) {
  const std::string& grey = space.reference.grey();
  std::vector<float> g(space.vertices.size(), 200);
  for (size_t i = 0; i < g.size(); ++i)
    if (space.vertices[i] < grey.size()) g[i] = static_cast<uint8_t>(grey[space.vertices[i]]);
  std::vector<float> sorted = g;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2), sorted.end());
  const float gain = sorted.empty() || sorted[sorted.size() / 2] <= 0 ? 1 : 200 / sorted[sorted.size() / 2];
  std::vector<cv::Vec3b> tint(g.size());
  for (size_t i = 0; i < g.size(); ++i) {
    const uint8_t v = static_cast<uint8_t>(std::clamp(gain * g[i], 0.0f, 255.0f));
    tint[i] = {v, v, v};
  }
  return tint;
}

cv::Rect2d Padded(const cv::Rect2d& b) {
  const double pad = 0.06 * std::max(b.width, b.height);
  return {b.x - pad, b.y - pad, b.width + 2 * pad, b.height + 2 * pad};
}

}  // namespace

Expected<std::vector<std::string>> WriteTransferPictures(const model::VisemeSpace& source,
                                                         const transfer::TransferResult& result,
                                                         const std::string& dir) {
  const model::VisemeSpace& target = result.space;
  const std::vector<cv::Vec3b> source_tint = GreyTint(source), target_tint = GreyTint(target);
  std::vector<Picture> pictures;
  const auto add = [&](const std::string& name, cv::Mat3b image) { pictures.push_back({name, std::move(image)}); };
  const std::vector<cv::Vec3f> rest_source = model::FacePointsAt(source, result.neutral);
  const std::vector<cv::Vec3f> rest_target = model::FacePointsAt(target, result.neutral);
  io::MeshView source_view, target_view;
  source_view.width = target_view.width = 260;
  source_view.height = target_view.height = 300;
  source_view.box_mm = Padded(io::MeshBox(rest_source));
  target_view.box_mm = Padded(io::MeshBox(rest_target));

  {  // The same visemes on both faces.
    struct Shown {
      std::string phone, caption;
    };
    const std::vector<Shown> shown = {{"", "rest (the target's pose)"}, {"AA", "/aa/"}, {"IY", "/iy/"},
                                      {"UW", "/uw/"},                   {"F", "/f/"},   {"M", "/m/"}};
    std::vector<Eigen::VectorXf> coordinates;
    std::vector<std::string> captions;
    for (const Shown& s : shown) {
      if (s.phone.empty()) {
        coordinates.push_back(result.neutral);
        captions.push_back(s.caption);
        continue;
      }
      for (const model::PhoneCluster& c : source.clusters)
        if (c.phone == s.phone && c.core_mean.size() == source.components()) {
          coordinates.push_back(c.core_mean.cast<float>());
          captions.push_back(s.caption + " core");
        }
    }
    std::vector<cv::Mat3b> tiles;
    std::vector<std::string> labels;
    for (size_t i = 0; i < coordinates.size(); ++i) {
      tiles.push_back(io::RenderMesh(model::FacePointsAt(source, coordinates[i]), source.faces, source_view, source_tint));
      labels.push_back("space: " + captions[i]);
    }
    for (size_t i = 0; i < coordinates.size(); ++i) {
      tiles.push_back(io::RenderMesh(model::FacePointsAt(target, coordinates[i]), target.faces, target_view, target_tint));
      labels.push_back("target: " + captions[i]);
    }
    add("visemes.png", io::Gallery(tiles, labels, static_cast<int>(coordinates.size())));
  }

  {  // The correspondence: the reference's texture on the target, and where the articulation comes from.
    const size_t n = result.source_triangle.size(), total = target.vertices.size();
    std::vector<cv::Vec3b> carried(total, cv::Vec3b(150, 90, 40));
    std::vector<cv::Vec3b> origin(total);
    for (size_t j = 0; j < total; ++j) {
      const size_t original = j < n ? j : result.copied_from[j - n];
      const int32_t t = result.source_triangle[original];
      if (t >= 0) {
        float g = 0;
        for (int c = 0; c < 3; ++c)
          g += result.source_weights[original][c] * source_tint[source.faces[3 * static_cast<size_t>(t) + static_cast<size_t>(c)]][0];
        const uint8_t v = static_cast<uint8_t>(std::clamp(g, 0.0f, 255.0f));
        carried[j] = {v, v, v};
      }
      // Red from the source, orange from its mirror image, blue fading to grey where filled.
      const float reach = j < result.reach.size() ? result.reach[j] : 0;
      if (j >= n)
        origin[j] = cv::Vec3b(255, 255, 0);  // the lip line's copies: cyan
      else if (t >= 0)
        origin[j] = result.mirrored_from_other_side[j] ? cv::Vec3b(40, 150, 245) : cv::Vec3b(50, 50, 220);
      else
        origin[j] = cv::Vec3b(static_cast<uint8_t>(150 + 90 * reach), static_cast<uint8_t>(150 - 40 * reach),
                              static_cast<uint8_t>(150 - 90 * reach));
    }
    io::MeshView big = target_view;
    big.width = 420;
    big.height = 480;
    add("correspondence.png",
        io::Gallery({io::RenderMesh(rest_target, target.faces, big, target_tint),
                     io::RenderMesh(rest_target, target.faces, big, carried),
                     io::RenderMesh(rest_target, target.faces, big, origin)},
                    {"the target, its own texture", "the space's reference texture carried onto it",
                     "red: from the space, orange: mirrored, blue: filled, cyan: lip cut"},
                    3));
  }

  return WritePictures(dir, pictures);
}

}  // namespace articula::cli
