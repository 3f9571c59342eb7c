#include "pipeline/model/viseme_space_file.h"

#include <cstring>
#include <map>

#include "articula/viseme_space.pb.h"
#include "pipeline/io/atomic_file.h"
#include "pipeline/io/mcap_reader.h"
#include "pipeline/io/mcap_writer.h"
#include "pipeline/io/proto_schema.h"
#include "pipeline/io/session.h"

namespace articula::model {

namespace {

constexpr const char* kMetadata = "articula.viseme_space";

template <typename T>
std::string Bytes(const T* data, size_t count) {
  return std::string(reinterpret_cast<const char*>(data), count * sizeof(T));
}

template <typename T>
bool FromBytes(const std::string& bytes, size_t count, T* out) {
  if (bytes.size() != count * sizeof(T)) return false;
  if (count > 0) std::memcpy(out, bytes.data(), bytes.size());
  return true;
}

proto::Basis BasisToProto(const WeightedPca& pca, const char* kind, const std::vector<double>& plain_share) {
  proto::Basis b;
  b.set_schema_version(1);
  b.set_kind(kind);
  const Eigen::Index d = pca.mean.size(), k = pca.components.cols();
  b.set_dimension(static_cast<uint32_t>(d));
  b.set_components(static_cast<uint32_t>(k));
  b.set_samples(static_cast<uint32_t>(pca.samples));
  b.set_weights(Bytes(pca.weights.data(), static_cast<size_t>(d)));
  b.set_mean(Bytes(pca.mean.data(), static_cast<size_t>(d)));
  // Column-major d x k is k contiguous columns: component j's values together.
  b.set_basis(Bytes(pca.components.data(), static_cast<size_t>(d * k)));
  const Eigen::MatrixXf dual_t = pca.dual.transpose();  // d x k, so each row of dual is contiguous
  b.set_dual(Bytes(dual_t.data(), static_cast<size_t>(d * k)));
  for (Eigen::Index j = 0; j < k; ++j) b.add_variance(pca.variance[j]);
  b.set_total_weighted_variance(pca.total_weighted_variance);
  for (double s : plain_share) b.add_plain_variance_share(s);
  return b;
}

Expected<WeightedPca> BasisFromProto(const proto::Basis& b) {
  const size_t d = b.dimension(), k = b.components();
  if (b.schema_version() != 1) return Status::Error("basis schema version " + std::to_string(b.schema_version()) + ", expected 1");
  if (d == 0 || k == 0 || static_cast<size_t>(b.variance_size()) != k)
    return Status::Error("basis '" + b.kind() + "': dimension, components and variances do not agree");
  WeightedPca p;
  p.mean.resize(static_cast<Eigen::Index>(d));
  p.weights.resize(static_cast<Eigen::Index>(d));
  p.components.resize(static_cast<Eigen::Index>(d), static_cast<Eigen::Index>(k));
  Eigen::MatrixXf dual_t(static_cast<Eigen::Index>(d), static_cast<Eigen::Index>(k));
  if (!FromBytes(b.mean(), d, p.mean.data()) || !FromBytes(b.weights(), d, p.weights.data()) ||
      !FromBytes(b.basis(), d * k, p.components.data()) || !FromBytes(b.dual(), d * k, dual_t.data()))
    return Status::Error("basis '" + b.kind() + "': an array does not hold dimension x components float32 values");
  p.dual = dual_t.transpose();
  p.variance.resize(static_cast<Eigen::Index>(k));
  for (size_t j = 0; j < k; ++j) p.variance[static_cast<Eigen::Index>(j)] = b.variance(static_cast<int>(j));
  p.total_weighted_variance = b.total_weighted_variance();
  p.samples = static_cast<int>(b.samples());
  return p;
}

proto::PhoneCluster ClusterToProto(const PhoneCluster& c, const std::string& viseme) {
  proto::PhoneCluster m;
  m.set_schema_version(1);
  m.set_phone(c.phone);
  m.set_viseme(viseme);
  m.set_frames(static_cast<uint32_t>(c.frames));
  m.set_occurrences(static_cast<uint32_t>(c.occurrences));
  m.set_core_frames(static_cast<uint32_t>(c.core_frames));
  for (Eigen::Index j = 0; j < c.mean.size(); ++j) m.add_mean(c.mean[j]);
  for (Eigen::Index r = 0; r < c.covariance.rows(); ++r)
    for (Eigen::Index j = 0; j < c.covariance.cols(); ++j) m.add_covariance(c.covariance(r, j));
  for (Eigen::Index j = 0; j < c.core_mean.size(); ++j) m.add_core_mean(c.core_mean[j]);
  m.set_duration_mean_s(c.duration_mean_s);
  m.set_duration_sd_s(c.duration_sd_s);
  m.set_duration_min_s(c.duration_min_s);
  m.set_duration_max_s(c.duration_max_s);
  m.set_lip_gap_mean_mm(c.aperture_mean_mm);
  m.set_core_lip_gap_mean_mm(c.core_aperture_mean_mm);
  return m;
}

Expected<PhoneCluster> ClusterFromProto(const proto::PhoneCluster& m, int k) {
  if (m.mean_size() != k || m.core_mean_size() != k || m.covariance_size() != k * k)
    return Status::Error("cluster '" + m.phone() + "': its mean, core mean or covariance does not have " +
                         std::to_string(k) + " components");
  PhoneCluster c;
  c.phone = m.phone();
  c.frames = static_cast<int>(m.frames());
  c.occurrences = static_cast<int>(m.occurrences());
  c.core_frames = static_cast<int>(m.core_frames());
  c.mean = Eigen::Map<const Eigen::VectorXd>(m.mean().data(), k);
  c.core_mean = Eigen::Map<const Eigen::VectorXd>(m.core_mean().data(), k);
  c.covariance = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      m.covariance().data(), k, k);
  c.duration_mean_s = m.duration_mean_s();
  c.duration_sd_s = m.duration_sd_s();
  c.duration_min_s = m.duration_min_s();
  c.duration_max_s = m.duration_max_s();
  c.aperture_mean_mm = m.lip_gap_mean_mm();
  c.core_aperture_mean_mm = m.core_lip_gap_mean_mm();
  return c;
}

class SpaceReader : public io::mcap::Visitor {
 public:
  void OnChannel(const io::mcap::Channel& c) override { topics_[c.id] = c.topic; }
  void OnMetadata(const io::mcap::Metadata& m) override {
    if (m.name != kMetadata) return;
    have_metadata_ = true;
    for (const auto& [key, value] : m.entries) {
      if (key.rfind("session.", 0) == 0) {
        const size_t i = std::strtoul(key.c_str() + 8, nullptr, 10);
        if (i < 100000) {
          if (space_.sessions.size() <= i) space_.sessions.resize(i + 1);
          space_.sessions[i] = value;
        }
      } else {
        space_.provenance[key] = value;
      }
    }
  }
  void OnMessage(const io::mcap::Message& m) override {
    if (!status_) return;
    const auto it = topics_.find(m.channel_id);
    if (it == topics_.end()) return;
    const std::string& topic = it->second;
    const int size = static_cast<int>(m.data.size());
    const auto parse = [&](google::protobuf::Message* msg) {
      if (msg->ParseFromArray(m.data.data(), size)) return true;
      Fail(topic + ": a message that does not parse");
      return false;
    };
    if (topic == "/viseme_space/reference") {
      if (parse(&space_.reference)) have_reference_ = true;
    } else if (topic == "/viseme_space/crop") {
      if (parse(&space_.crop)) have_crop_ = true;
    } else if (topic == "/viseme_space/vertices") {
      proto::SpaceVertices v;
      if (!parse(&v)) return;
      const size_t n = v.count();
      space_.vertices.resize(n);
      space_.vertex_weights.resize(n);
      if (!FromBytes(v.reference_index(), n, space_.vertices.data()) || !FromBytes(v.weight(), n, space_.vertex_weights.data()) ||
          v.faces().size() % 12 != 0)
        return Fail(topic + ": reference_index, weight or faces do not fit its count " + std::to_string(n));
      space_.faces.resize(v.faces().size() / 4);
      FromBytes(v.faces(), space_.faces.size(), space_.faces.data());
      space_.weights_source = v.weights_source();
      space_.lips.upper = v.upper_lip_vertex();
      space_.lips.lower = v.lower_lip_vertex();
      have_vertices_ = true;
    } else if (topic == "/viseme_space/shape" || topic == "/viseme_space/texture") {
      proto::Basis b;
      if (!parse(&b)) return;
      auto pca = BasisFromProto(b);
      if (!pca) return Fail(topic + ": " + pca.message());
      if (topic == "/viseme_space/shape") {
        space_.shape = std::move(*pca);
        space_.plain_variance_share.assign(b.plain_variance_share().begin(), b.plain_variance_share().end());
        have_shape_ = true;
      } else {
        space_.texture = std::move(*pca);
      }
    } else if (topic == "/viseme_space/cluster") {
      if (!have_shape_) return Fail(topic + ": a cluster before the shape basis");
      proto::PhoneCluster c;
      if (!parse(&c)) return;
      auto cluster = ClusterFromProto(c, space_.components());
      if (!cluster) return Fail(topic + ": " + cluster.message());
      space_.clusters.push_back(std::move(*cluster));
      space_.cluster_visemes.push_back(c.viseme());
    } else if (topic == "/viseme_space/frame") {
      if (!have_shape_) return Fail(topic + ": a frame before the shape basis");
      proto::TrainingFrame f;
      if (!parse(&f)) return;
      if (f.coordinates_size() != space_.components())
        return Fail(topic + ": 3D frame " + std::to_string(f.frame_index()) + " does not have " +
                    std::to_string(space_.components()) + " coordinates");
      SpaceFrame sf;
      sf.session = f.session_index();
      sf.frame_index = f.frame_index();
      sf.time_ns = f.time_ns();
      sf.phone = f.phone();
      sf.occurrence = f.occurrence();
      sf.pca_sample = f.pca_sample();
      sf.core = f.core();
      sf.coordinates = Eigen::Map<const Eigen::VectorXf>(f.coordinates().data(), f.coordinates_size());
      sf.texture_coordinates =
          Eigen::Map<const Eigen::VectorXf>(f.texture_coordinates().data(), f.texture_coordinates_size());
      sf.lip_gap_mm = f.lip_gap_mm();
      space_.frames.push_back(std::move(sf));
    }
  }

  Status Finish() {
    if (!status_) return status_;
    if (!have_metadata_ && !have_shape_)
      return Status::Error("not a viseme space (no " + std::string(kMetadata) +
                           " metadata or /viseme_space/shape channel; written by `articula train`)");
    if (!have_reference_ || !have_crop_ || !have_vertices_ || !have_shape_)
      return Status::Error("incomplete viseme space: reference, crop, vertices or shape basis missing (cut short?)");
    const size_t m = space_.vertices.size();
    if (static_cast<size_t>(space_.shape.mean.size()) != 3 * m)
      return Status::Error("the shape basis has dimension " + std::to_string(space_.shape.mean.size()) + ", expected 3 x " +
                           std::to_string(m) + " vertices");
    for (uint32_t v : space_.vertices)
      if (v >= space_.reference.vertex_count()) return Status::Error("a shape vertex past the reference's vertices");
    for (uint32_t f : space_.faces)
      if (f >= m) return Status::Error("a face index past the shape vertices");
    if (space_.texture && static_cast<size_t>(space_.texture->mean.size()) != m)
      return Status::Error("the texture basis does not have one dimension per shape vertex");
    if (space_.lips.upper >= static_cast<int>(m) || space_.lips.lower >= static_cast<int>(m))
      return Status::Error("a lip vertex past the shape vertices");
    if (space_.lips.found()) {
      const float* v = reinterpret_cast<const float*>(space_.reference.vertices().data());
      if (space_.reference.vertices().size() != 12ull * space_.reference.vertex_count())
        return Status::Error("the reference's vertices do not fit its vertex count");
      const auto at = [&](int i) {
        const uint32_t r = space_.vertices[static_cast<size_t>(i)];
        return Eigen::Vector3f(v[3 * r], v[3 * r + 1], v[3 * r + 2]);
      };
      space_.lips.reference_distance_mm = (at(space_.lips.upper) - at(space_.lips.lower)).norm();
    }
    return Status::Ok();
  }
  VisemeSpace& space() { return space_; }

 private:
  void Fail(const std::string& message) {
    if (status_) status_ = Status::Error(message);
  }
  std::map<uint16_t, std::string> topics_;
  VisemeSpace space_;
  bool have_metadata_ = false, have_reference_ = false, have_crop_ = false, have_vertices_ = false, have_shape_ = false;
  Status status_ = Status::Ok();
};

}  // namespace

Status WriteVisemeSpace(const VisemeSpace& space, const std::string& path) {
  io::AtomicFile file(path);
  auto writer = io::mcap::Writer::Open(file.temp_path(), io::SessionWriterOptions());
  if (!writer) return Status::Error(path + ": " + writer.message());
  io::mcap::Writer& w = **writer;
  auto ch_ref = io::AddProtobufChannel<proto::RegistrationReference>(&w, "/viseme_space/reference");
  auto ch_crop = io::AddProtobufChannel<proto::RegistrationCrop>(&w, "/viseme_space/crop");
  auto ch_vert = io::AddProtobufChannel<proto::SpaceVertices>(&w, "/viseme_space/vertices");
  auto ch_shape = io::AddProtobufChannel<proto::Basis>(&w, "/viseme_space/shape");
  auto ch_tex = io::AddProtobufChannel<proto::Basis>(&w, "/viseme_space/texture");
  auto ch_cluster = io::AddProtobufChannel<proto::PhoneCluster>(&w, "/viseme_space/cluster");
  auto ch_frame = io::AddProtobufChannel<proto::TrainingFrame>(&w, "/viseme_space/frame");
  if (!ch_ref || !ch_crop || !ch_vert || !ch_shape || !ch_tex || !ch_cluster || !ch_frame)
    return Status::Error(path + ": cannot add the viseme space's channels");
  io::mcap::Metadata meta{kMetadata, space.provenance};
  meta.entries["schema_version"] = "1";
  meta.entries["sessions"] = std::to_string(space.sessions.size());
  for (size_t i = 0; i < space.sessions.size(); ++i) meta.entries["session." + std::to_string(i)] = space.sessions[i];
  if (Status s = w.WriteMetadata(meta); !s) return Status::Error(path + ": " + s.message());
  uint32_t seq = 0;
  const auto put = [&](uint16_t ch, const google::protobuf::Message& m) {
    return w.WriteMessage(ch, seq++, 0, 0, m.SerializeAsString());
  };
  proto::SpaceVertices v;
  v.set_schema_version(1);
  v.set_count(static_cast<uint32_t>(space.vertices.size()));
  v.set_reference_index(Bytes(space.vertices.data(), space.vertices.size()));
  v.set_weight(Bytes(space.vertex_weights.data(), space.vertex_weights.size()));
  v.set_faces(Bytes(space.faces.data(), space.faces.size()));
  v.set_weights_source(space.weights_source);
  v.set_upper_lip_vertex(space.lips.upper);
  v.set_lower_lip_vertex(space.lips.lower);
  Status s = put(*ch_ref, space.reference);
  if (s) s = put(*ch_crop, space.crop);
  if (s) s = put(*ch_vert, v);
  if (s) s = put(*ch_shape, BasisToProto(space.shape, "shape", space.plain_variance_share));
  if (s && space.texture) s = put(*ch_tex, BasisToProto(*space.texture, "texture", {}));
  for (size_t c = 0; s && c < space.clusters.size(); ++c)
    s = put(*ch_cluster, ClusterToProto(space.clusters[c], c < space.cluster_visemes.size() ? space.cluster_visemes[c] : ""));
  for (size_t i = 0; s && i < space.frames.size(); ++i) {
    const SpaceFrame& f = space.frames[i];
    proto::TrainingFrame m;
    m.set_schema_version(1);
    m.set_session_index(f.session);
    m.set_frame_index(f.frame_index);
    m.set_time_ns(f.time_ns);
    m.set_phone(f.phone);
    m.set_occurrence(f.occurrence);
    m.set_pca_sample(f.pca_sample);
    m.set_core(f.core);
    for (Eigen::Index j = 0; j < f.coordinates.size(); ++j) m.add_coordinates(f.coordinates[j]);
    for (Eigen::Index j = 0; j < f.texture_coordinates.size(); ++j) m.add_texture_coordinates(f.texture_coordinates[j]);
    m.set_lip_gap_mm(f.lip_gap_mm);
    s = put(*ch_frame, m);
  }
  if (!s) return Status::Error(path + ": " + s.message());
  if (Status c = w.Close(); !c) return Status::Error(path + ": " + c.message());
  return file.Commit();
}

Expected<VisemeSpace> ReadVisemeSpace(const std::string& path) {
  SpaceReader reader;
  auto r = io::mcap::ReadFile(path, &reader);
  if (!r) return Status::Error(path + ": " + r.message());
  if (!r->complete) return Status::Error(path + ": the viseme space file was cut short (" + r->warning + ")");
  if (Status s = reader.Finish(); !s) return Status::Error(path + ": " + s.message());
  return std::move(reader.space());
}

}  // namespace articula::model
