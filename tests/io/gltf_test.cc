// The morph-target GLB writer: the container read back byte by byte (header,
// chunks, JSON, BIN data against the camera-frame input), the morph-weights
// animation's structure and bytes, the winding and normals of a
// camera-facing surface in glTF's frame, the Khronos glTF Validator's
// verdict, and bad input refused with one error and no file.
#include "pipeline/io/gltf_morph.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <limits>
#include <sstream>

#include <gtest/gtest.h>

#include "pipeline/mesh/grid_mesh.h"
#include "tests/support/cli_runner.h"
#include "tests/support/test_data.h"

namespace articula::io {
namespace {

namespace fs = std::filesystem;

// A small strict JSON reader: enough to walk the glTF JSON (no JSON library
// is a dependency of the tests). Any syntax error fails the parse.
struct Json {
  enum Kind { kNull, kBool, kNumber, kString, kArray, kObject } kind = kNull;
  bool boolean = false;
  double number = 0;
  std::string string;
  std::vector<Json> items;         // array elements, or object values
  std::vector<std::string> keys;   // object keys, beside items

  bool Has(const std::string& key) const {
    for (const std::string& k : keys)
      if (k == key) return true;
    return false;
  }
  const Json& operator[](const std::string& key) const {
    static const Json kMissing;
    for (size_t i = 0; i < keys.size(); ++i)
      if (keys[i] == key) return items[i];
    return kMissing;
  }
  const Json& operator[](size_t i) const {
    static const Json kMissing;
    return i < items.size() ? items[i] : kMissing;
  }
  size_t size() const { return items.size(); }
  int Int() const { return static_cast<int>(number); }
};

class JsonReader {
 public:
  explicit JsonReader(const std::string& text) : s_(text) {}

  // The document, or an error naming the byte offset.
  bool Read(Json* out, std::string* error) {
    *out = Value();
    Space();
    if (ok_ && i_ != s_.size()) Fail("trailing characters");
    if (!ok_) *error = "JSON error at byte " + std::to_string(i_) + ": " + why_;
    return ok_;
  }

 private:
  void Fail(const char* why) {
    if (ok_) why_ = why;
    ok_ = false;
  }
  void Space() {
    while (i_ < s_.size() && (s_[i_] == ' ' || s_[i_] == '\n' || s_[i_] == '\r' || s_[i_] == '\t')) ++i_;
  }
  bool Eat(char c) {
    Space();
    if (i_ < s_.size() && s_[i_] == c) return ++i_, true;
    return false;
  }
  bool Word(const char* w) {
    const size_t n = std::strlen(w);
    if (s_.compare(i_, n, w) != 0) return false;
    i_ += n;
    return true;
  }
  std::string String() {
    std::string out;
    if (!Eat('"')) return Fail("expected a string"), out;
    while (ok_) {
      if (i_ >= s_.size()) return Fail("unterminated string"), out;
      const char c = s_[i_++];
      if (c == '"') break;
      if (static_cast<unsigned char>(c) < 0x20) return Fail("control character in string"), out;
      if (c != '\\') {
        out += c;
        continue;
      }
      if (i_ >= s_.size()) return Fail("unterminated escape"), out;
      const char e = s_[i_++];
      const std::string simple = "\"\\/bfnrt", meaning = "\"\\/\b\f\n\r\t";
      if (const size_t k = simple.find(e); k != std::string::npos) {
        out += meaning[k];
      } else if (e == 'u' && i_ + 4 <= s_.size()) {
        const unsigned code = std::stoul(s_.substr(i_, 4), nullptr, 16);
        i_ += 4;
        if (code < 0x80) {
          out += static_cast<char>(code);
        } else if (code < 0x800) {
          out += static_cast<char>(0xC0 | (code >> 6));
          out += static_cast<char>(0x80 | (code & 0x3F));
        } else {
          out += static_cast<char>(0xE0 | (code >> 12));
          out += static_cast<char>(0x80 | ((code >> 6) & 0x3F));
          out += static_cast<char>(0x80 | (code & 0x3F));
        }
      } else {
        return Fail("bad escape"), out;
      }
    }
    return out;
  }
  Json Value() {
    Json v;
    Space();
    if (i_ >= s_.size()) return Fail("unexpected end"), v;
    const char c = s_[i_];
    if (c == '{') {
      v.kind = Json::kObject;
      ++i_;
      if (Eat('}')) return v;
      do {
        v.keys.push_back(String());
        if (!Eat(':')) return Fail("expected ':'"), v;
        v.items.push_back(Value());
      } while (ok_ && Eat(','));
      if (!Eat('}')) Fail("expected '}'");
    } else if (c == '[') {
      v.kind = Json::kArray;
      ++i_;
      if (Eat(']')) return v;
      do v.items.push_back(Value());
      while (ok_ && Eat(','));
      if (!Eat(']')) Fail("expected ']'");
    } else if (c == '"') {
      v.kind = Json::kString;
      v.string = String();
    } else if (Word("true")) {
      v.kind = Json::kBool;
      v.boolean = true;
    } else if (Word("false")) {
      v.kind = Json::kBool;
    } else if (Word("null")) {
      v.kind = Json::kNull;
    } else {
      const size_t start = i_;
      while (i_ < s_.size() && std::strchr("+-0123456789.eE", s_[i_]) != nullptr) ++i_;
      if (i_ == start) return Fail("unexpected character"), v;
      size_t used = 0;
      v.kind = Json::kNumber;
      v.number = std::stod(s_.substr(start, i_ - start), &used);
      if (used != i_ - start) Fail("bad number");
    }
    return v;
  }

  const std::string& s_;
  size_t i_ = 0;
  bool ok_ = true;
  std::string why_;
};

std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

uint32_t U32(const std::string& bytes, size_t at) {
  uint32_t v = 0;
  std::memcpy(&v, bytes.data() + at, 4);
  return v;
}

// A GLB read back with the checks of the container itself.
struct Glb {
  Json json;
  std::string json_text, bin;
};

void ReadGlb(const std::string& path, Glb* glb) {
  const std::string bytes = ReadBytes(path);
  ASSERT_GE(bytes.size(), 28u) << path;
  EXPECT_EQ(U32(bytes, 0), 0x46546C67u) << "magic 'glTF'";
  EXPECT_EQ(U32(bytes, 4), 2u) << "GLB version";
  ASSERT_EQ(U32(bytes, 8), bytes.size()) << "header length is the file's";
  const uint32_t json_length = U32(bytes, 12);
  EXPECT_EQ(U32(bytes, 16), 0x4E4F534Au) << "first chunk is JSON";
  EXPECT_EQ(json_length % 4, 0u);
  ASSERT_LE(20u + json_length + 8u, bytes.size());
  glb->json_text = bytes.substr(20, json_length);
  const size_t bin_at = 20 + json_length;
  const uint32_t bin_length = U32(bytes, bin_at);
  EXPECT_EQ(U32(bytes, bin_at + 4), 0x004E4942u) << "second chunk is BIN";
  EXPECT_EQ(bin_length % 4, 0u);
  ASSERT_EQ(bin_at + 8 + bin_length, bytes.size()) << "BIN is the last chunk and ends the file";
  glb->bin = bytes.substr(bin_at + 8, bin_length);
  // JSON padding is spaces, and what precedes it is one JSON document.
  std::string error;
  ASSERT_TRUE(JsonReader(glb->json_text).Read(&glb->json, &error)) << error << "\n" << glb->json_text;
  const size_t end = glb->json_text.find_last_not_of(' ');
  EXPECT_EQ(glb->json_text[end], '}');
  EXPECT_LT(glb->json_text.size() - end - 1, 4u) << "at most 3 bytes of padding";
}

// The bytes of an accessor's elements, checked against its bufferView.
std::string AccessorBytes(const Glb& glb, int accessor, size_t element_size) {
  const Json& a = glb.json["accessors"][accessor];
  const Json& view = glb.json["bufferViews"][a["bufferView"].Int()];
  const size_t offset = view["byteOffset"].Int() + a["byteOffset"].Int();
  const size_t bytes = a["count"].Int() * element_size;
  EXPECT_EQ(offset % 4, 0u) << "accessor " << accessor;
  EXPECT_LE(bytes, static_cast<size_t>(view["byteLength"].Int())) << "accessor " << accessor;
  EXPECT_LE(offset + bytes, glb.bin.size()) << "accessor " << accessor;
  if (offset + bytes > glb.bin.size()) return "";
  return glb.bin.substr(offset, bytes);
}

std::vector<cv::Vec3f> Vec3Accessor(const Glb& glb, int accessor) {
  const Json& a = glb.json["accessors"][accessor];
  EXPECT_EQ(a["componentType"].Int(), 5126) << "FLOAT";
  EXPECT_EQ(a["type"].string, "VEC3");
  const std::string bytes = AccessorBytes(glb, accessor, 12);
  std::vector<cv::Vec3f> out(bytes.size() / 12);
  for (size_t i = 0; i < out.size(); ++i)
    for (int k = 0; k < 3; ++k) std::memcpy(&out[i][k], bytes.data() + 12 * i + 4 * k, 4);
  return out;
}

// The documented conversion, spelled out: camera mm -> glTF m, y up, z toward the viewer.
cv::Vec3f Converted(const cv::Vec3f& p) {
  return {static_cast<float>(1e-3 * p[0]), static_cast<float>(-1e-3 * p[1]), static_cast<float>(-1e-3 * p[2])};
}

// An organized grid of 5 x 4 points 1.5 mm apart, 500 mm in front of the
// camera, on the plane z = 500 + slope * x, meshed as the pipeline meshes
// depth fields (counter-clockwise seen from the camera).
MorphMesh GridSurface(double slope) {
  DepthField depth;
  depth.points_mm.create(4, 5);
  depth.texture.create(4, 5);
  depth.valid = cv::Mat1b(4, 5, uchar{255});
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 5; ++c) {
      const float x = 1.5f * (c - 2) + 0.123f, y = 1.5f * (r - 1.5f) - 0.37f;
      depth.points_mm(r, c) = cv::Vec3f(x, y, static_cast<float>(500.0 + slope * x));
      depth.texture(r, c) = static_cast<uchar>(40 + 10 * (5 * r + c));
    }
  Mesh grid;
  mesh::BuildGridMesh(depth, mesh::GridMeshOptions{}, &grid);
  MorphMesh m;
  m.name = "viseme space \"mean\"";
  for (int64_t i = 0; i < grid.VertexCount(); ++i) {
    const Eigen::Vector3f& p = grid.vertices_mm[i];
    m.vertices.emplace_back(p.x(), p.y(), p.z());
  }
  m.grey = grid.grey;
  for (const Eigen::Vector3i& f : grid.faces)
    for (int k = 0; k < 3; ++k) m.faces.push_back(static_cast<uint32_t>(f[k]));
  return m;
}

// Two components: a bulge toward the camera peaking at the centre, and a
// sideways shear with values that are not round in binary.
void AddTargets(MorphMesh* m) {
  MorphTarget bulge{"PC1", {}}, shear{"PC2 (jaw)", {}};
  for (size_t i = 0; i < m->vertices.size(); ++i) {
    const cv::Vec3f& p = m->vertices[i];
    bulge.displacements.emplace_back(0.f, 0.f, static_cast<float>(-2.0 * std::exp(-0.2 * (p[0] * p[0] + p[1] * p[1]))));
    shear.displacements.emplace_back(0.1f * static_cast<float>(i), -0.7f * p[1], 0.01f);
  }
  m->targets = {bulge, shear};
}

// A talking face's weights at 25 fps: key k at k / 25 s (floats, not round
// in binary), target t's weight a sine of its own frequency and sign.
MorphAnimation Speech(size_t keys, size_t targets) {
  MorphAnimation a;
  a.name = "speech";
  for (size_t k = 0; k < keys; ++k) {
    a.times_s.push_back(static_cast<float>(k / 25.0));
    for (size_t t = 0; t < targets; ++t)
      a.weights.push_back(static_cast<float>((t % 2 == 0 ? 1.3 : -0.45) * std::sin(0.7 * (t + 1) * k)));
  }
  return a;
}

std::vector<float> FloatAccessor(const Glb& glb, int accessor) {
  const Json& a = glb.json["accessors"][accessor];
  EXPECT_EQ(a["componentType"].Int(), 5126) << "FLOAT";
  EXPECT_EQ(a["type"].string, "SCALAR");
  const std::string bytes = AccessorBytes(glb, accessor, 4);
  std::vector<float> out(bytes.size() / 4);
  std::memcpy(out.data(), bytes.data(), bytes.size());
  return out;
}

TEST(Gltf, ContainerAndDataRoundTrip) {
  const fs::path dir = ::articula::testing::TempDir("gltf_roundtrip");
  MorphMesh m = GridSurface(0.0);
  AddTargets(&m);
  ASSERT_EQ(m.vertices.size(), 20u);
  ASSERT_EQ(m.faces.size(), 3u * 2 * 4 * 3);  // 4 x 3 cells, two triangles each
  const std::string path = (dir / "space.glb").string();
  const Status s = WriteMorphGlb(m, path);
  ASSERT_TRUE(s) << s.message();
  Glb glb;
  ReadGlb(path, &glb);
  if (::testing::Test::HasFatalFailure()) return;
  const Json& j = glb.json;

  // The required structure, and the names viewers show.
  EXPECT_EQ(j["asset"]["version"].string, "2.0");
  EXPECT_EQ(j["scene"].Int(), 0);
  ASSERT_EQ(j["scenes"].size(), 1u);
  EXPECT_EQ(j["scenes"][0]["nodes"][0].Int(), 0);
  EXPECT_EQ(j["nodes"][0]["mesh"].Int(), 0);
  EXPECT_EQ(j["nodes"][0]["name"].string, m.name);
  ASSERT_EQ(j["meshes"].size(), 1u);
  const Json& mesh = j["meshes"][0];
  EXPECT_EQ(mesh["name"].string, m.name);
  ASSERT_EQ(mesh["primitives"].size(), 1u);
  const Json& prim = mesh["primitives"][0];
  EXPECT_EQ(prim["mode"].Int(), 4) << "TRIANGLES";
  for (const char* attribute : {"POSITION", "NORMAL", "COLOR_0"})
    EXPECT_TRUE(prim["attributes"].Has(attribute)) << attribute;
  ASSERT_EQ(prim["targets"].size(), 2u);
  ASSERT_EQ(mesh["weights"].size(), 2u);
  ASSERT_EQ(mesh["extras"]["targetNames"].size(), 2u);
  for (size_t t = 0; t < 2; ++t) {
    EXPECT_EQ(mesh["weights"][t].number, 0.0);
    EXPECT_EQ(mesh["extras"]["targetNames"][t].string, m.targets[t].name);
    EXPECT_EQ(prim["targets"][t].keys, std::vector<std::string>{"POSITION"});
  }
  EXPECT_FALSE(j.Has("animations")) << "no animation given";
  ASSERT_EQ(j["buffers"].size(), 1u);
  EXPECT_FALSE(j["buffers"][0].Has("uri")) << "the GLB's own BIN chunk";
  EXPECT_EQ(static_cast<size_t>(j["buffers"][0]["byteLength"].Int()), glb.bin.size());

  // Indices as written.
  const Json& ia = j["accessors"][prim["indices"].Int()];
  EXPECT_EQ(ia["componentType"].Int(), 5125) << "UNSIGNED_INT";
  EXPECT_EQ(ia["type"].string, "SCALAR");
  EXPECT_EQ(j["bufferViews"][ia["bufferView"].Int()]["target"].Int(), 34963) << "ELEMENT_ARRAY_BUFFER";
  const std::string index_bytes = AccessorBytes(glb, prim["indices"].Int(), 4);
  ASSERT_EQ(index_bytes.size(), m.faces.size() * 4);
  EXPECT_EQ(std::memcmp(index_bytes.data(), m.faces.data(), index_bytes.size()), 0);

  // Positions and displacements: exactly the documented conversion, with
  // min/max equal to the data's (as the float's exact value).
  const auto check_vec3 = [&](int accessor, const std::vector<cv::Vec3f>& camera_mm, const char* what) {
    const std::vector<cv::Vec3f> got = Vec3Accessor(glb, accessor);
    ASSERT_EQ(got.size(), camera_mm.size()) << what;
    cv::Vec3f lo = got[0], hi = got[0];
    for (size_t i = 0; i < got.size(); ++i) {
      const cv::Vec3f want = Converted(camera_mm[i]);
      for (int k = 0; k < 3; ++k) {
        EXPECT_EQ(got[i][k], want[k]) << what << " vertex " << i << " component " << k;
        lo[k] = std::min(lo[k], got[i][k]);
        hi[k] = std::max(hi[k], got[i][k]);
      }
    }
    const Json& a = j["accessors"][accessor];
    ASSERT_EQ(a["min"].size(), 3u) << what;
    ASSERT_EQ(a["max"].size(), 3u) << what;
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(a["min"][k].number, static_cast<double>(lo[k])) << what << " min " << k;
      EXPECT_EQ(a["max"][k].number, static_cast<double>(hi[k])) << what << " max " << k;
    }
  };
  check_vec3(prim["attributes"]["POSITION"].Int(), m.vertices, "POSITION");
  for (size_t t = 0; t < 2; ++t)
    check_vec3(prim["targets"][t]["POSITION"].Int(), m.targets[t].displacements, m.targets[t].name.c_str());
  // Metres, y up, z toward the viewer: the surface 500 mm in front of the
  // camera lies at z = -0.5 m, and the bulge toward the camera is +z.
  const int pos = prim["attributes"]["POSITION"].Int();
  EXPECT_NEAR(j["accessors"][pos]["max"][2].number, -0.5, 1e-7);
  EXPECT_NEAR(j["accessors"][prim["targets"][0]["POSITION"].Int()]["max"][2].number, 2e-3, 2e-4);

  // Grey in all three channels, opaque, normalized bytes.
  const Json& ca = j["accessors"][prim["attributes"]["COLOR_0"].Int()];
  EXPECT_EQ(ca["componentType"].Int(), 5121) << "UNSIGNED_BYTE";
  EXPECT_EQ(ca["type"].string, "VEC4");
  EXPECT_TRUE(ca["normalized"].boolean);
  const std::string rgba = AccessorBytes(glb, prim["attributes"]["COLOR_0"].Int(), 4);
  ASSERT_EQ(rgba.size(), 4 * m.grey.size());
  for (size_t i = 0; i < m.grey.size(); ++i) {
    for (int k = 0; k < 3; ++k) EXPECT_EQ(static_cast<uint8_t>(rgba[4 * i + k]), m.grey[i]) << "vertex " << i;
    EXPECT_EQ(static_cast<uint8_t>(rgba[4 * i + 3]), 255);
  }
  for (size_t v = 0; v < j["bufferViews"].size(); ++v) {
    if (static_cast<int>(v) == ia["bufferView"].Int()) continue;
    EXPECT_EQ(j["bufferViews"][v]["target"].Int(), 34962) << "bufferView " << v << ": ARRAY_BUFFER for vertex data";
  }
}

// The animation: one sampler from key times to key-major weights, one
// channel on the mesh's node, the data after the mesh's in the same BIN
// chunk, and the mesh itself written exactly as without the animation.
TEST(Gltf, MorphWeightsAnimationRoundTrip) {
  const fs::path dir = ::articula::testing::TempDir("gltf_animation");
  MorphMesh m = GridSurface(0.0);
  AddTargets(&m);
  const std::string still_path = (dir / "still.glb").string(), path = (dir / "speech.glb").string();
  ASSERT_TRUE(WriteMorphGlb(m, still_path));
  m.animation = Speech(6, 2);  // 0.2 s at 25 fps
  const MorphAnimation& anim = *m.animation;
  const Status s = WriteMorphGlb(m, path);
  ASSERT_TRUE(s) << s.message();
  Glb still, glb;
  ReadGlb(still_path, &still);
  ReadGlb(path, &glb);
  if (::testing::Test::HasFatalFailure()) return;
  const Json& j = glb.json;

  ASSERT_EQ(j["animations"].size(), 1u);
  const Json& a = j["animations"][0];
  EXPECT_EQ(a["name"].string, "speech");
  ASSERT_EQ(a["samplers"].size(), 1u);
  ASSERT_EQ(a["channels"].size(), 1u);
  const Json& sampler = a["samplers"][0];
  EXPECT_EQ(sampler["interpolation"].string, "LINEAR");
  const Json& channel = a["channels"][0];
  EXPECT_EQ(channel["sampler"].Int(), 0);
  EXPECT_EQ(channel["target"].keys, (std::vector<std::string>{"node", "path"}));
  EXPECT_EQ(channel["target"]["node"].Int(), 0) << "the mesh's node";
  EXPECT_EQ(j["nodes"][0]["mesh"].Int(), 0);
  EXPECT_EQ(channel["target"]["path"].string, "weights");

  // Input: 6 float times with min and max (required by glTF for sampler
  // input) equal to the first and last as the float's exact value.
  const int input = sampler["input"].Int(), output = sampler["output"].Int();
  const Json& ia = j["accessors"][input];
  EXPECT_EQ(ia["count"].Int(), 6);
  ASSERT_EQ(ia["min"].size(), 1u);
  ASSERT_EQ(ia["max"].size(), 1u);
  EXPECT_EQ(ia["min"][0].number, 0.0);
  EXPECT_EQ(ia["max"][0].number, static_cast<double>(static_cast<float>(5 / 25.0)));
  const std::vector<float> times = FloatAccessor(glb, input);
  ASSERT_EQ(times.size(), 6u);
  EXPECT_EQ(std::memcmp(times.data(), anim.times_s.data(), 6 * 4), 0) << "the times' bytes as given";
  // Output: 6 keys x 2 targets, key-major, bytes as given.
  const Json& oa = j["accessors"][output];
  EXPECT_EQ(oa["count"].Int(), 12) << "keys x targets";
  const std::vector<float> weights = FloatAccessor(glb, output);
  ASSERT_EQ(weights.size(), 12u);
  EXPECT_EQ(std::memcmp(weights.data(), anim.weights.data(), 12 * 4), 0) << "the weights' bytes as given";
  EXPECT_EQ(weights[2 * 3 + 1], static_cast<float>(-0.45 * std::sin(0.7 * 2 * 3))) << "key 3, target 1";
  // Not GPU data: no bufferView target (the validator reports one as a
  // usage conflict) and no stride (glTF forbids it for animation data).
  for (const int accessor : {input, output}) {
    const Json& view = j["bufferViews"][j["accessors"][accessor]["bufferView"].Int()];
    EXPECT_FALSE(view.Has("target")) << "accessor " << accessor;
    EXPECT_FALSE(view.Has("byteStride")) << "accessor " << accessor;
  }

  // The mesh as without the animation: same accessors and views first, and
  // the still file's BIN a prefix of this one, the animation after it on
  // 4 bytes.
  ASSERT_EQ(j["accessors"].size(), still.json["accessors"].size() + 2);
  EXPECT_EQ(input, static_cast<int>(still.json["accessors"].size()));
  EXPECT_EQ(j["bufferViews"].size(), still.json["bufferViews"].size() + 2);
  ASSERT_GE(glb.bin.size(), still.bin.size() + (6 + 12) * 4);
  EXPECT_EQ(glb.bin.substr(0, still.bin.size()), still.bin);
  EXPECT_EQ(j["bufferViews"][ia["bufferView"].Int()]["byteOffset"].Int(), static_cast<int>(still.bin.size()));
  EXPECT_EQ(static_cast<size_t>(j["buffers"][0]["byteLength"].Int()), glb.bin.size());
  EXPECT_EQ(j["meshes"][0]["weights"].size(), 2u) << "still opens on the mean face where animations are off";
  EXPECT_FALSE(still.json.Has("animations"));

  // Unnamed, one key: no name, and min = max.
  m.animation = MorphAnimation{"", {0.5f}, {0.25f, -1.f}};
  ASSERT_TRUE(WriteMorphGlb(m, path));
  ReadGlb(path, &glb);
  if (::testing::Test::HasFatalFailure()) return;
  EXPECT_FALSE(glb.json["animations"][0].Has("name"));
  const Json& one = glb.json["accessors"][glb.json["animations"][0]["samplers"][0]["input"].Int()];
  EXPECT_EQ(one["count"].Int(), 1);
  EXPECT_EQ(one["min"][0].number, 0.5);
  EXPECT_EQ(one["max"][0].number, 0.5);
  EXPECT_EQ(FloatAccessor(glb, glb.json["animations"][0]["samplers"][0]["output"].Int()),
            (std::vector<float>{0.25f, -1.f}));
}

// Normals of a plane facing the camera, fronto-parallel and slanted by
// dz/dx = 0.5: in glTF the surface faces +z (the viewer) with unit normal
// (s, 0, 1) / |(s, 0, 1)| (from the camera-frame normal (s, 0, -1)), every
// triangle's winding agrees, and the NORMAL accessor holds it per vertex.
TEST(Gltf, CameraFacingSurfaceFacesTheViewer) {
  const fs::path dir = ::articula::testing::TempDir("gltf_normals");
  for (const double slope : {0.0, 0.5}) {
    SCOPED_TRACE("slope " + std::to_string(slope));
    const MorphMesh m = GridSurface(slope);
    const std::string path = (dir / "plane.glb").string();
    const Status s = WriteMorphGlb(m, path);
    ASSERT_TRUE(s) << s.message();
    Glb glb;
    ReadGlb(path, &glb);
    if (::testing::Test::HasFatalFailure()) return;
    const Json& prim = glb.json["meshes"][0]["primitives"][0];
    EXPECT_FALSE(prim.Has("targets"));
    EXPECT_FALSE(glb.json["meshes"][0].Has("weights"));
    const std::vector<cv::Vec3f> p = Vec3Accessor(glb, prim["attributes"]["POSITION"].Int());
    const std::vector<cv::Vec3f> n = Vec3Accessor(glb, prim["attributes"]["NORMAL"].Int());
    const std::string index_bytes = AccessorBytes(glb, prim["indices"].Int(), 4);
    std::vector<uint32_t> f(index_bytes.size() / 4);
    std::memcpy(f.data(), index_bytes.data(), index_bytes.size());
    ASSERT_EQ(n.size(), p.size());
    ASSERT_EQ(f.size(), m.faces.size());
    const cv::Vec3f want = cv::normalize(cv::Vec3f(static_cast<float>(slope), 0.f, 1.f));
    // The positions are floats of ~0.5 m (ulp 6e-8 m) on cells of 1.5 mm:
    // a face normal is good to ~1e-4; the vertex normals average them.
    for (size_t t = 0; t < f.size(); t += 3) {
      const cv::Vec3f face = cv::normalize((p[f[t + 1]] - p[f[t]]).cross(p[f[t + 2]] - p[f[t]]));
      EXPECT_GT(face[2], 0.f) << "triangle " << t / 3 << " is a back face for the viewer";
      EXPECT_LT(cv::norm(face - want), 1e-4) << "triangle " << t / 3;
    }
    for (size_t i = 0; i < n.size(); ++i) {
      EXPECT_NEAR(cv::norm(n[i]), 1.0, 1e-6) << "vertex " << i;
      EXPECT_LT(cv::norm(n[i] - want), 1e-4) << "vertex " << i << " normal " << n[i];
    }
  }
}

using ::articula::testing::RunCapture;

// Runs tests/interop/validate_gltf.mjs on a file and reads its report.
bool Validate(const std::string& path, Json* report, std::string* raw) {
  const fs::path interop = ARTICULA_INTEROP_DIR;
  *raw = RunCapture("node " + (interop / "validate_gltf.mjs").string() + " '" + path + "' 2>&1");
  std::string error;
  const bool ok = JsonReader(raw->substr(0, raw->find_last_not_of("\n") + 1)).Read(report, &error);
  if (!ok) *raw += "\n(" + error + ")";
  return ok;
}

std::string Messages(const Json& report) {
  std::string out;
  for (const Json& m : report["messages"].items)
    out += "  " + m["severity"].string + " " + m["code"].string + " " + m["pointer"].string + ": " + m["message"].string + "\n";
  return out;
}

TEST(Gltf, KhronosValidatorFindsNoErrorsOrWarnings) {
  const fs::path interop = ARTICULA_INTEROP_DIR;
  if (!fs::is_regular_file(interop / "node_modules" / "gltf-validator" / "package.json") ||
      RunCapture("command -v node").empty())
    GTEST_SKIP() << "gltf-validator not installed: run 'make test' or 'npm ci --prefix " << interop.string() << "'";
  const fs::path dir = ::articula::testing::TempDir("gltf_validator");
  MorphMesh with = GridSurface(0.3);
  AddTargets(&with);
  MorphMesh bare = GridSurface(0.0);
  bare.grey.clear();
  bare.name.clear();
  MorphMesh animated = with;
  animated.animation = Speech(26, 2);  // 1 s at 25 fps
  MorphMesh one_key = with;
  one_key.animation = MorphAnimation{"", {0.f}, {1.f, 0.5f}};
  for (const auto& [name, m] : {std::pair<const char*, const MorphMesh*>{"targets_grey", &with},
                                {"bare", &bare},
                                {"animated", &animated},
                                {"one_key", &one_key}}) {
    SCOPED_TRACE(name);
    const std::string path = (dir / (std::string(name) + ".glb")).string();
    const Status s = WriteMorphGlb(*m, path);
    ASSERT_TRUE(s) << s.message();
    Json report;
    std::string raw;
    ASSERT_TRUE(Validate(path, &report, &raw)) << raw;
    ASSERT_FALSE(report.Has("failure")) << raw;
    EXPECT_EQ(report["numErrors"].Int(), 0) << Messages(report);
    EXPECT_EQ(report["numWarnings"].Int(), 0) << Messages(report);
    EXPECT_EQ(report["info"]["totalVertexCount"].Int(), 20);
    EXPECT_EQ(report["info"]["totalTriangleCount"].Int(), 24);
    EXPECT_EQ(report["info"]["hasMorphTargets"].boolean, !m->targets.empty());
    EXPECT_EQ(report["info"]["animationCount"].Int(), m->animation ? 1 : 0);
    std::cout << "glTF Validator " << report["validator"].string << ", " << name << ".glb: "
              << report["numErrors"].Int() << " errors, " << report["numWarnings"].Int() << " warnings, "
              << report["numInfos"].Int() << " infos, " << report["numHints"].Int() << " hints\n"
              << Messages(report);
  }

  // The validator is not vacuous here: the same file with one position
  // moved past the accessor's max is an error it reports.
  const std::string path = (dir / "targets_grey.glb").string();
  Glb glb;
  ReadGlb(path, &glb);
  if (::testing::Test::HasFatalFailure()) return;
  const Json& pa = glb.json["accessors"][glb.json["meshes"][0]["primitives"][0]["attributes"]["POSITION"].Int()];
  std::string bytes = ReadBytes(path);
  const size_t at = 20 + glb.json_text.size() + 8 + glb.json["bufferViews"][pa["bufferView"].Int()]["byteOffset"].Int();
  const float moved = 1.0f;  // 1 m, beyond max x (a few mm)
  std::memcpy(bytes.data() + at, &moved, 4);
  const std::string broken = (dir / "broken.glb").string();
  std::ofstream(broken, std::ios::binary) << bytes;
  Json report;
  std::string raw;
  ASSERT_TRUE(Validate(broken, &report, &raw)) << raw;
  EXPECT_GE(report["numErrors"].Int(), 1) << raw;
  EXPECT_NE(raw.find("ACCESSOR_MAX_MISMATCH"), std::string::npos) << raw;
  EXPECT_NE(std::system(("node " + (interop / "validate_gltf.mjs").string() + " '" + broken + "' >/dev/null").c_str()), 0)
      << "the script exits non-zero on errors";

  // Nor for the animation: key 2's time set to key 1's is an error.
  const std::string animated_path = (dir / "animated.glb").string();
  ReadGlb(animated_path, &glb);
  if (::testing::Test::HasFatalFailure()) return;
  const Json& ta = glb.json["accessors"][glb.json["animations"][0]["samplers"][0]["input"].Int()];
  bytes = ReadBytes(animated_path);
  const size_t times_at =
      20 + glb.json_text.size() + 8 + glb.json["bufferViews"][ta["bufferView"].Int()]["byteOffset"].Int();
  std::memcpy(bytes.data() + times_at + 2 * 4, bytes.data() + times_at + 1 * 4, 4);
  std::ofstream(broken, std::ios::binary) << bytes;
  ASSERT_TRUE(Validate(broken, &report, &raw)) << raw;
  EXPECT_GE(report["numErrors"].Int(), 1) << raw;
  EXPECT_NE(raw.find("ACCESSOR_ANIMATION_INPUT_NON_INCREASING"), std::string::npos) << raw;
}

TEST(Gltf, BadInputIsOneClearErrorAndNoFile) {
  const fs::path dir = ::articula::testing::TempDir("gltf_bad");
  const std::string path = (dir / "space.glb").string();
  MorphMesh good = GridSurface(0.0);
  AddTargets(&good);
  struct Case {
    const char* name;
    std::function<void(MorphMesh*)> spoil;
    const char* expected;
  };
  const float nan = std::nanf(""), inf = std::numeric_limits<float>::infinity();
  const std::vector<Case> cases = {
      {"no vertices", [](MorphMesh* m) { *m = MorphMesh{}; }, "the mesh has no vertices"},
      {"no faces", [](MorphMesh* m) { m->faces.clear(); }, "the mesh has no triangles"},
      {"faces not triples", [](MorphMesh* m) { m->faces.pop_back(); }, "71 face indices, not a multiple of 3"},
      {"index out of range", [](MorphMesh* m) { m->faces[7] = 20; },
       "face index 7 (triangle 2) is 20, but the mesh has 20 vertices"},
      {"grey size", [](MorphMesh* m) { m->grey.resize(19); }, "grey has 19 values for 20 vertices"},
      {"target size", [](MorphMesh* m) { m->targets[1].displacements.resize(21); },
       "morph target 1 (\"PC2 (jaw)\") has 21 displacements for 20 vertices"},
      {"NaN vertex", [nan](MorphMesh* m) { m->vertices[3][1] = nan; }, "vertex 3 is not finite"},
      {"infinite displacement", [inf](MorphMesh* m) { m->targets[0].displacements[5][2] = inf; },
       "morph target 0 (\"PC1\"): the displacement of vertex 5 is not finite"},
      // The animation: 6 keys at 0, 0.04, ... 0.2 s for the 2 targets.
      {"animation without targets",
       [](MorphMesh* m) {
         m->targets.clear();
         m->animation = Speech(6, 2);
       },
       "the animation \"speech\" animates morph weights, but the mesh has no morph targets"},
      {"no keys", [](MorphMesh* m) { m->animation = MorphAnimation{"speech", {}, {}}; },
       "the animation \"speech\" has no keys"},
      {"weights size",
       [](MorphMesh* m) {
         m->animation = Speech(6, 2);
         m->animation->weights.pop_back();
       },
       "the animation \"speech\" has 11 weights for 6 keys x 2 targets (12, key-major)"},
      {"repeated time",
       [](MorphMesh* m) {
         m->animation = Speech(6, 2);
         m->animation->times_s[3] = m->animation->times_s[2];
       },
       "the animation \"speech\": the time of key 3 (0.08 s) is not after key 2's (0.08 s)"},
      {"decreasing time",
       [](MorphMesh* m) {
         m->animation = Speech(6, 2);
         m->animation->times_s[4] = 0.1f;
       },
       "the animation \"speech\": the time of key 4 (0.1 s) is not after key 3's (0.12 s)"},
      {"negative time",
       [](MorphMesh* m) {
         m->animation = Speech(6, 2);
         m->animation->times_s[0] = -0.04f;
       },
       "the animation \"speech\": the time of key 0 (-0.04 s) is negative"},
      {"NaN time",
       [nan](MorphMesh* m) {
         m->animation = Speech(6, 2);
         m->animation->times_s[2] = nan;
       },
       "the animation \"speech\": the time of key 2 (nan s) is not finite"},
      {"infinite time",
       [inf](MorphMesh* m) {
         m->animation = Speech(6, 2);
         m->animation->times_s[5] = inf;
       },
       "the animation \"speech\": the time of key 5 (inf s) is not finite"},
      {"NaN weight",
       [nan](MorphMesh* m) {
         m->animation = Speech(6, 2);
         m->animation->weights[2 * 3 + 1] = nan;
       },
       "the animation \"speech\": the weight of morph target 1 (\"PC2 (jaw)\") at key 3 is not finite"},
  };
  for (const Case& c : cases) {
    MorphMesh m = good;
    c.spoil(&m);
    const Status s = WriteMorphGlb(m, path);
    ASSERT_FALSE(s) << c.name;
    EXPECT_EQ(s.message().rfind(path + ": ", 0), 0u) << c.name << ": the error names the file: " << s.message();
    EXPECT_NE(s.message().find(c.expected), std::string::npos) << c.name << ": " << s.message();
    EXPECT_EQ(std::count(s.message().begin(), s.message().end(), '\n'), 0) << c.name << ": one line";
    EXPECT_TRUE(fs::is_empty(dir)) << c.name << ": left a file behind";
  }

  // Unwritable: a missing directory, and a target that is a directory (the
  // rename fails after the data is written: the temporary goes too).
  const std::string missing = (dir / "absent" / "space.glb").string();
  Status s = WriteMorphGlb(good, missing);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.message().rfind(missing + ": cannot create file", 0), 0u) << s.message();
  fs::create_directory(dir / "taken.glb");
  s = WriteMorphGlb(good, (dir / "taken.glb").string());
  ASSERT_FALSE(s);
  EXPECT_EQ(s.message().rfind((dir / "taken.glb").string() + ": cannot write", 0), 0u) << s.message();
  int entries = 0;
  for (const auto& e : fs::directory_iterator(dir)) entries += e.path().filename() != "taken.glb";
  EXPECT_EQ(entries, 0) << "a temporary left behind";

  // A failed write leaves an existing file as it was.
  ASSERT_TRUE(WriteMorphGlb(good, path));
  const std::string before = ReadBytes(path);
  MorphMesh bad = good;
  bad.faces[0] = 99;
  EXPECT_FALSE(WriteMorphGlb(bad, path));
  EXPECT_EQ(ReadBytes(path), before);
}

}  // namespace
}  // namespace articula::io
