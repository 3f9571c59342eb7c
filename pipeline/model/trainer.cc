#include "pipeline/model/trainer.h"

#include <chrono>
#include <cmath>
#include <cstring>
#include <set>
#include <tuple>

#include "pipeline/register/registered_file.h"

namespace articula::model {

namespace {

using Clock = std::chrono::steady_clock;
double MsSince(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }

// One PCA sample candidate from the first pass: every reference vertex,
// since the crop is known only at the end of the files.
struct Candidate {
  size_t source = 0;
  uint32_t session_index = 0;
  uint64_t frame = 0;
  std::string shape, valid, texture;
};

// The frame's label; null outside speech, and for a session left out
// (*left_out set).
const TrainLabel* LabelOf(const TrainSource& src, const std::vector<SessionLabels>& labels,
                          const proto::RegisteredFrame& f, Status* error, bool* left_out) {
  *left_out = f.session_index() < src.session_of.size() && src.session_of[f.session_index()] == -1;
  if (*left_out) return nullptr;
  if (f.session_index() >= src.session_of.size() || src.session_of[f.session_index()] < 0 ||
      static_cast<size_t>(src.session_of[f.session_index()]) >= labels.size()) {
    *error = Status::Error(src.registered + ": 3D frame " + std::to_string(f.frame_index()) + " of session index " +
                           std::to_string(f.session_index()) + ", which has no labels");
    return nullptr;
  }
  const SessionLabels& l = labels[static_cast<size_t>(src.session_of[f.session_index()])];
  const auto it = l.find(f.frame_index());
  return it == l.end() ? nullptr : &it->second;
}

std::vector<Eigen::Vector3f> ReferencePositions(const proto::RegistrationReference& ref,
                                                const std::vector<uint32_t>& vertices) {
  const float* v = reinterpret_cast<const float*>(ref.vertices().data());
  std::vector<Eigen::Vector3f> out;
  out.reserve(vertices.size());
  for (uint32_t i : vertices) out.emplace_back(v[3 * i], v[3 * i + 1], v[3 * i + 2]);
  return out;
}

std::vector<Eigen::Vector3d> MouthMarkers(const proto::RegistrationReference& ref) {
  std::vector<Eigen::Vector3d> out;
  for (const auto& m : ref.markers())
    if (m.mouth()) out.emplace_back(m.x(), m.y(), m.z());
  return out;
}

// The sample matrix: crop vertices of each candidate; entries without
// surface take the mean of the others'.
Eigen::MatrixXf SampleMatrix(const std::vector<const Candidate*>& sample, const std::vector<uint32_t>& vertices,
                             bool texture) {
  const Eigen::Index per = texture ? 1 : 3;
  const Eigen::Index d = per * static_cast<Eigen::Index>(vertices.size());
  const Eigen::Index n = static_cast<Eigen::Index>(sample.size());
  Eigen::MatrixXf X(d, n);
  Eigen::Matrix<bool, Eigen::Dynamic, Eigen::Dynamic> ok(d, n);
  for (Eigen::Index s = 0; s < n; ++s) {
    const Candidate& c = *sample[static_cast<size_t>(s)];
    const float* shape = reinterpret_cast<const float*>(c.shape.data());
    for (size_t i = 0; i < vertices.size(); ++i) {
      const uint32_t v = vertices[i];
      const bool valid = c.valid[v] != 0 && std::isfinite(shape[3 * v]) && std::isfinite(shape[3 * v + 1]) &&
                         std::isfinite(shape[3 * v + 2]);
      for (Eigen::Index k = 0; k < per; ++k) {
        const Eigen::Index j = per * static_cast<Eigen::Index>(i) + k;
        ok(j, s) = valid;
        X(j, s) = !valid ? 0.0f
                  : texture ? static_cast<float>(static_cast<uint8_t>(c.texture[v]))
                            : shape[3 * v + static_cast<size_t>(k)];
      }
    }
  }
  for (Eigen::Index j = 0; j < d; ++j) {
    double sum = 0;
    int count = 0;
    for (Eigen::Index s = 0; s < n; ++s)
      if (ok(j, s)) {
        sum += X(j, s);
        ++count;
      }
    const float mean = count > 0 ? static_cast<float>(sum / count) : 0.0f;
    for (Eigen::Index s = 0; s < n; ++s)
      if (!ok(j, s)) X(j, s) = mean;
  }
  return X;
}

int MissingInCrop(const std::string& shape_bytes, const std::string& valid, const std::vector<uint32_t>& vertices) {
  const float* shape = reinterpret_cast<const float*>(shape_bytes.data());
  int missing = 0;
  for (uint32_t v : vertices)
    if (valid[v] == 0 || !std::isfinite(shape[3 * v])) ++missing;
  return missing;
}

}  // namespace

bool TrainOptions::IsValid(std::string* error) const {
  if (pca_every < 1) {
    *error = "--pca-every must be >= 1";
    return false;
  }
  if (pca.components < 1) {
    *error = "--components must be >= 1";
    return false;
  }
  if (!(max_missing_fraction >= 0 && max_missing_fraction <= 1)) {
    *error = "max_missing_fraction must be in [0, 1]";
    return false;
  }
  return mouth.IsValid(error);
}

Expected<VisemeSpace> TrainVisemeSpace(const std::vector<TrainSource>& sources, const std::vector<SessionLabels>& labels,
                                       const TrainOptions& options, TrainCounts* counts, const TrainProgress& progress) {
  std::string error;
  if (!options.IsValid(&error)) return Status::Error(error);
  if (sources.empty()) return Status::Error("no registered sequences to train on");
  *counts = TrainCounts();
  counts->registered_per_session.assign(labels.size(), 0);
  VisemeSpace space;
  const auto report = [&](const char* stage, uint64_t done, uint64_t total) {
    if (progress) progress(stage, done, total);
  };

  // Pass 1: the reference, the common crop and the PCA's sample.
  auto t = Clock::now();
  std::vector<Candidate> candidates;
  std::vector<uint8_t> in_crop;
  uint64_t labelled = 0, seen = 0;
  for (size_t si = 0; si < sources.size(); ++si) {
    const TrainSource& src = sources[si];
    reg::RegisteredFileCallbacks cb;
    cb.on_reference = [&](const proto::RegistrationReference& r) -> Status {
      if (si == 0) {
        space.reference = r;
        return Status::Ok();
      }
      if (r.vertex_count() != space.reference.vertex_count() || r.vertices() != space.reference.vertices())
        return Status::Error("registered to another reference face (" + r.session() + " 3D frame " +
                             std::to_string(r.frame_index()) + ") than " + sources[0].registered + " (" +
                             space.reference.session() + " 3D frame " +
                             std::to_string(space.reference.frame_index()) + "); one space needs one reference");
      return Status::Ok();
    };
    cb.on_frame = [&](const proto::RegisteredFrame& f) -> Status {
      Status e = Status::Ok();
      bool left_out = false;
      const TrainLabel* label = LabelOf(src, labels, f, &e, &left_out);
      if (!e) return e;
      if (++seen % 200 == 0) report("sample", seen, 0);
      if (label == nullptr) return Status::Ok();
      if (labelled++ % static_cast<uint64_t>(options.pca_every) != 0) return Status::Ok();
      Candidate c;
      c.source = si;
      c.session_index = f.session_index();
      c.frame = f.frame_index();
      c.shape = f.shape();
      c.valid = f.vertex_valid();
      if (options.texture) {
        if (f.texture().size() != f.vertex_count())
          return Status::Error("3D frame " + std::to_string(f.frame_index()) + " has no texture (needed for --texture)");
        c.texture = f.texture();
      }
      candidates.push_back(std::move(c));
      return Status::Ok();
    };
    cb.on_crop = [&](const proto::RegistrationCrop& crop) -> Status {
      const std::string& m = crop.vertex_in_crop();
      if (in_crop.empty()) {
        in_crop.assign(m.begin(), m.end());
        space.crop = crop;
      } else {
        for (size_t i = 0; i < in_crop.size(); ++i) in_crop[i] = in_crop[i] && m[i];
        std::string& cells = *space.crop.mutable_cell_mask();
        for (size_t i = 0; i < cells.size() && i < crop.cell_mask().size(); ++i)
          cells[i] = static_cast<char>(cells[i] & crop.cell_mask()[i]);
        space.crop.set_frames(space.crop.frames() + crop.frames());
      }
      return Status::Ok();
    };
    auto r = reg::ReadRegisteredFile(src.registered, cb);
    if (!r) return r.status();
  }
  if (labelled == 0)
    return Status::Error("no registered 3D frame lies inside aligned speech: nothing to train on");

  const proto::RegistrationReference& ref = space.reference;
  for (uint32_t i = 0; i < ref.vertex_count(); ++i)
    if (in_crop[i]) space.vertices.push_back(i);
  if (space.vertices.size() < 3) return Status::Error("the common crop holds fewer than 3 vertices");
  space.crop.set_vertex_in_crop(std::string(in_crop.begin(), in_crop.end()));
  space.crop.set_vertices_in_crop(static_cast<uint32_t>(space.vertices.size()));
  {
    std::vector<int64_t> shape_of(ref.vertex_count(), -1);
    for (size_t i = 0; i < space.vertices.size(); ++i) shape_of[space.vertices[i]] = static_cast<int64_t>(i);
    const uint32_t* f = reinterpret_cast<const uint32_t*>(ref.faces().data());
    for (size_t i = 0; i + 2 < ref.faces().size() / 4; i += 3)
      if (shape_of[f[i]] >= 0 && shape_of[f[i + 1]] >= 0 && shape_of[f[i + 2]] >= 0)
        for (int k = 0; k < 3; ++k) space.faces.push_back(static_cast<uint32_t>(shape_of[f[i + static_cast<size_t>(k)]]));
  }
  const std::vector<Eigen::Vector3f> positions = ReferencePositions(ref, space.vertices);
  const std::vector<Eigen::Vector3d> mouth = MouthMarkers(ref);
  space.lips = FindLipVertices(positions, mouth);
  space.weights_source = options.weights;
  if (options.weights == "mouth") {
    auto w = MouthWeights(positions, mouth, options.mouth);
    if (!w) return w.status();
    space.vertex_weights = std::move(*w);
  } else if (options.weights == "none") {
    space.vertex_weights.assign(space.vertices.size(), 1.0f);
  } else {
    auto w = ReadVertexWeights(options.weights, ref.vertex_count());
    if (!w) return w.status();
    for (uint32_t v : space.vertices) space.vertex_weights.push_back((*w)[v]);
  }

  const int max_missing = static_cast<int>(options.max_missing_fraction * static_cast<double>(space.vertices.size()));
  std::vector<const Candidate*> sample;
  std::set<std::tuple<size_t, uint32_t, uint64_t>> sampled;
  for (const Candidate& c : candidates)
    if (MissingInCrop(c.shape, c.valid, space.vertices) <= max_missing) {
      sample.push_back(&c);
      sampled.emplace(c.source, c.session_index, c.frame);
    }
  counts->sample_ms = MsSince(t);
  if (sample.size() < 2)
    return Status::Error("only " + std::to_string(sample.size()) + " complete frames for the PCA (every " +
                         std::to_string(options.pca_every) + "th of " + std::to_string(labelled) +
                         " labelled frames); at least 2 are needed (lower --pca-every)");

  // The weighted PCA, and the plain one of the same sample for comparison.
  t = Clock::now();
  report("pca", 0, sample.size());
  {
    const Eigen::MatrixXf X = SampleMatrix(sample, space.vertices, false);
    Eigen::VectorXf w(X.rows());
    for (size_t i = 0; i < space.vertices.size(); ++i)
      w.segment<3>(static_cast<Eigen::Index>(3 * i)).setConstant(space.vertex_weights[i]);
    auto pca = FitWeightedPca(X, w, options.pca);
    if (!pca) return pca.status();
    space.shape = std::move(*pca);
    space.plain_variance_share = PlainVarianceShares(X, options.pca.components);
  }
  if (options.texture) {
    const Eigen::MatrixXf X = SampleMatrix(sample, space.vertices, true);
    const Eigen::VectorXf w = Eigen::Map<const Eigen::VectorXf>(space.vertex_weights.data(),
                                                               static_cast<Eigen::Index>(space.vertex_weights.size()));
    auto pca = FitWeightedPca(X, w, options.pca);
    if (!pca) return pca.status();
    space.texture = std::move(*pca);
  }
  counts->pca_samples = sample.size();
  candidates.clear();
  counts->pca_ms = MsSince(t);

  // Pass 2: every labelled frame projected.
  t = Clock::now();
  std::vector<LabelledFrame> labelled_frames;
  std::vector<std::string> visemes_of;  // per space frame
  Eigen::VectorXf x, tex(static_cast<Eigen::Index>(space.vertices.size()));
  for (size_t si = 0; si < sources.size(); ++si) {
    const TrainSource& src = sources[si];
    reg::RegisteredFileCallbacks cb;
    cb.on_frame = [&](const proto::RegisteredFrame& f) -> Status {
      ++counts->registered;
      if (counts->registered % 200 == 0) report("project", counts->registered, seen);
      Status e = Status::Ok();
      bool left_out = false;
      const TrainLabel* label = LabelOf(src, labels, f, &e, &left_out);
      if (!e) return e;
      if (left_out) {
        ++counts->sessions_left_out;
        return Status::Ok();
      }
      ++counts->registered_per_session[static_cast<size_t>(src.session_of[f.session_index()])];
      if (label == nullptr) {
        ++counts->outside_speech;
        return Status::Ok();
      }
      const int missing = ShapeVectorOf(space, f.shape(), f.vertex_valid(), &x);
      if (missing > max_missing) {
        ++counts->incomplete;
        return Status::Ok();
      }
      counts->missing_vertices += static_cast<uint64_t>(missing);
      SpaceFrame sf;
      sf.session = static_cast<uint32_t>(src.session_of[f.session_index()]);
      sf.frame_index = f.frame_index();
      sf.time_ns = f.time_ns();
      sf.phone = label->phone;
      sf.occurrence = label->occurrence;
      sf.pca_sample = sampled.count({si, f.session_index(), f.frame_index()}) > 0;
      sf.coordinates = Project(space.shape, x);
      sf.lip_gap_mm = LipGapMm(space.lips, x);
      if (space.texture) {
        for (size_t i = 0; i < space.vertices.size(); ++i)
          tex[static_cast<Eigen::Index>(i)] = static_cast<float>(static_cast<uint8_t>(f.texture()[space.vertices[i]]));
        sf.texture_coordinates = Project(*space.texture, tex);
      }
      LabelledFrame lf;
      lf.coordinates = sf.coordinates;
      lf.phone = sf.phone;
      lf.occurrence = static_cast<int>(sf.occurrence);
      lf.lip_aperture_mm = sf.lip_gap_mm;
      labelled_frames.push_back(std::move(lf));
      visemes_of.push_back(label->viseme);
      space.frames.push_back(std::move(sf));
      return Status::Ok();
    };
    auto r = reg::ReadRegisteredFile(src.registered, cb);
    if (!r) return r.status();
  }
  counts->used = space.frames.size();
  counts->project_ms = MsSince(t);
  if (space.frames.empty()) return Status::Error("every labelled frame was incomplete: nothing to cluster");

  t = Clock::now();
  report("cluster", 0, space.frames.size());
  auto clusters = ClusterByPhone(labelled_frames, options.clusters);
  if (!clusters) return clusters.status();
  space.clusters = std::move(*clusters);
  for (const PhoneCluster& c : space.clusters) {
    for (size_t i : c.core) space.frames[i].core = true;
    space.cluster_visemes.push_back(visemes_of[c.core.empty() ? 0 : c.core.front()]);
  }
  counts->cluster_ms = MsSince(t);
  return space;
}

}  // namespace articula::model
