// A registered sequence (docs/FORMATS.md, "Registered sequences") written
// from shapes made up by the caller: a flat grid face with mouth markers
// ringing a point, every vertex in the crop. For the trainer's tests and
// benchmark, where the shapes must be known exactly.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "articula/registration.pb.h"
#include "pipeline/core/status.h"
#include "pipeline/io/mcap_writer.h"
#include "pipeline/io/proto_schema.h"
#include "pipeline/io/session.h"

namespace articula::testing {

// cols x rows vertices `step` mm apart from (x0, y0), on the plane z.
struct GridFace {
  std::vector<float> vertices;
  std::vector<uint32_t> faces;
  int cols = 0, rows = 0;
  std::vector<std::array<double, 2>> mouth_markers;  // (x, y) on the plane
  GridFace(int c, int r, float step, float x0, float y0, float z) : cols(c), rows(r) {
    for (int j = 0; j < rows; ++j)
      for (int i = 0; i < cols; ++i) {
        vertices.push_back(x0 + step * static_cast<float>(i));
        vertices.push_back(y0 + step * static_cast<float>(j));
        vertices.push_back(z);
      }
    for (int j = 0; j + 1 < rows; ++j)
      for (int i = 0; i + 1 < cols; ++i) {
        const uint32_t a = static_cast<uint32_t>(j * cols + i), b = a + 1, d = a + static_cast<uint32_t>(cols);
        for (uint32_t v : {a, d, b, b, d, d + 1}) faces.push_back(v);
      }
  }
  size_t count() const { return vertices.size() / 3; }
  float x(size_t i) const { return vertices[3 * i]; }
  float y(size_t i) const { return vertices[3 * i + 1]; }
};

template <typename T>
std::string BytesOf(const std::vector<T>& v) {
  return std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
}

// Frame f's shape (xyz per vertex, starting as the face's), validity (1)
// and texture (128) are set by `fill`.
using FillFrame = std::function<void(size_t f, std::vector<float>* shape, std::vector<uint8_t>* valid,
                                     std::string* texture)>;

inline Status WriteSyntheticRegistered(const std::string& path, const GridFace& face, size_t frames,
                                       const FillFrame& fill) {
  auto w = io::mcap::Writer::Open(path, io::SessionWriterOptions());
  if (!w) return w.status();
  const auto channel = [&](const google::protobuf::Descriptor* d, const char* topic) -> uint16_t {
    auto ch = io::AddProtobufChannel(w->get(), d, topic);
    return ch ? *ch : 0;
  };
  const uint16_t ch_ref = channel(proto::RegistrationReference::descriptor(), "/registration/reference");
  const uint16_t ch_frame = channel(proto::RegisteredFrame::descriptor(), "/registration/frame");
  const uint16_t ch_crop = channel(proto::RegistrationCrop::descriptor(), "/registration/crop");
  if (Status s = (*w)->WriteMetadata({"articula.registration", {{"session.0", "synthetic.mcap"}}}); !s) return s;
  const size_t n = face.count();
  proto::RegistrationReference ref;
  ref.set_schema_version(1);
  ref.set_session("synthetic.mcap");
  ref.set_vertex_count(static_cast<uint32_t>(n));
  ref.set_vertices(BytesOf(face.vertices));
  std::vector<uint16_t> cells;
  for (int r = 0; r < face.rows; ++r)
    for (int c = 0; c < face.cols; ++c) {
      cells.push_back(static_cast<uint16_t>(c));
      cells.push_back(static_cast<uint16_t>(r));
    }
  ref.set_vertex_cells(BytesOf(cells));
  ref.set_faces(BytesOf(face.faces));
  ref.set_grey(std::string(n, '\x80'));
  for (const auto& [x, y] : face.mouth_markers) {
    auto* m = ref.add_markers();
    m->set_x(x);
    m->set_y(y);
    m->set_z(face.vertices[2]);
    m->set_mouth(true);
  }
  if (Status s = (*w)->WriteMessage(ch_ref, 0, 0, 0, ref.SerializeAsString()); !s) return s;
  std::vector<float> shape;
  std::vector<uint8_t> valid;
  std::string texture;
  proto::RegisteredFrame m;
  for (size_t f = 0; f < frames; ++f) {
    m.Clear();
    m.set_schema_version(1);
    m.set_frame_index(f);
    m.set_time_ns(static_cast<int64_t>(f) * 25'000'000);
    for (int k = 0; k < 9; ++k) m.add_rotation(k % 4 == 0 ? 1 : 0);
    for (int k = 0; k < 3; ++k) m.add_translation(0);
    m.set_vertex_count(static_cast<uint32_t>(n));
    shape = face.vertices;
    valid.assign(n, 1);
    texture.assign(n, '\x80');
    fill(f, &shape, &valid, &texture);
    m.set_shape(BytesOf(shape));
    m.set_vertex_valid(BytesOf(valid));
    m.set_texture(texture);
    if (Status s = (*w)->WriteMessage(ch_frame, static_cast<uint32_t>(f), f + 1, f + 1, m.SerializeAsString()); !s)
      return s;
  }
  proto::RegistrationCrop crop;
  crop.set_schema_version(1);
  crop.set_vertex_in_crop(std::string(n, '\x01'));
  crop.set_vertices_in_crop(static_cast<uint32_t>(n));
  if (Status s = (*w)->WriteMessage(ch_crop, 0, frames + 1, frames + 1, crop.SerializeAsString()); !s) return s;
  return (*w)->Close();
}

}  // namespace articula::testing
