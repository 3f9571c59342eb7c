// The .glb reader: what io::WriteMorphGlb writes comes back (positions in
// glTF's frame, faces, grey; morph targets ignored); a hand-built file with a
// node hierarchy (translation + scale, a matrix), an indexed and an
// unindexed primitive, a strided and an offset accessor gives the world
// positions and offset faces; each bad file is one error naming the file;
// cut or corrupted files are errors or consistent meshes, never a crash.
#include "pipeline/io/gltf_read.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "pipeline/io/gltf_morph.h"
#include "tests/support/test_data.h"

namespace articula::io {
namespace {

namespace fs = std::filesystem;

std::string WriteFile(const fs::path& dir, const std::string& name, const std::string& bytes) {
  const std::string path = (dir / name).string();
  std::ofstream(path, std::ios::binary) << bytes;
  return path;
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Little-endian values (the tests run on little-endian hosts, as the writer).
template <typename T>
void Put(std::string* out, T v) {
  out->append(reinterpret_cast<const char*>(&v), sizeof(T));
}

void SetU32(std::string* bytes, size_t at, uint32_t v) { std::memcpy(bytes->data() + at, &v, 4); }

// A GLB container: header, JSON chunk (space-padded), BIN chunk (zero-padded)
// unless with_bin is false.
std::string Glb(std::string json, std::string bin, bool with_bin = true) {
  json.append((4 - json.size() % 4) % 4, ' ');
  bin.append((4 - bin.size() % 4) % 4, '\0');
  std::string out;
  Put<uint32_t>(&out, 0x46546C67);
  Put<uint32_t>(&out, 2);
  Put<uint32_t>(&out, static_cast<uint32_t>(12 + 8 + json.size() + (with_bin ? 8 + bin.size() : 0)));
  Put<uint32_t>(&out, static_cast<uint32_t>(json.size()));
  Put<uint32_t>(&out, 0x4E4F534A);
  out += json;
  if (!with_bin) return out;
  Put<uint32_t>(&out, static_cast<uint32_t>(bin.size()));
  Put<uint32_t>(&out, 0x004E4942);
  return out + bin;
}

MorphMesh SmallMorphMesh() {
  MorphMesh m;
  m.vertices = {{-10, 20, 400}, {15, 22, 405.5f}, {12, -30, 398}, {-8, -25, 402}};
  m.faces = {0, 1, 2, 0, 2, 3};
  m.grey = {10, 100, 200, 255};
  m.targets = {{"open", {{0, 1, 0}, {0, 2, 0}, {0, -1, 0}, {1, 0, 0}}}};
  m.name = "face";
  return m;
}

TEST(GlbRead, WhatWriteMorphGlbWritesComesBack) {
  const fs::path dir = ::articula::testing::TempDir("glb_read_round");
  for (const bool with_grey : {true, false}) {
    MorphMesh written = SmallMorphMesh();
    if (!with_grey) written.grey.clear();
    const std::string path = (dir / "morph.glb").string();
    ASSERT_TRUE(WriteMorphGlb(written, path));
    auto mesh = ReadGlb(path);
    ASSERT_TRUE(mesh) << mesh.message();
    ASSERT_EQ(mesh->VertexCount(), 4);
    for (size_t i = 0; i < 4; ++i) {
      // glTF's frame: 1e-3 * (x, -y, -z) of the camera point in mm.
      const cv::Vec3f& cam = written.vertices[i];
      const Eigen::Vector3f& g = mesh->vertices_mm[i];
      EXPECT_NEAR(g.x(), 1e-3 * cam[0], 1e-6) << i;
      EXPECT_NEAR(g.y(), -1e-3 * cam[1], 1e-6) << i;
      EXPECT_NEAR(g.z(), -1e-3 * cam[2], 1e-6) << i;
    }
    ASSERT_EQ(mesh->FaceCount(), 2);
    EXPECT_EQ(mesh->faces[0], Eigen::Vector3i(0, 1, 2));
    EXPECT_EQ(mesh->faces[1], Eigen::Vector3i(0, 2, 3));
    EXPECT_EQ(mesh->grey, written.grey);
  }
}

// Two nodes, node 1 a child of node 0; node 2 is outside the scene. Mesh 0:
// a unit quad indexed with uint16, positions every 16 bytes, normalized
// uint8 colours; mesh 1: an unindexed triangle 12 bytes into its view.
//   node 0: translation (1, 2, 3), scale 2:   p -> 2 p + (1, 2, 3)
//   node 1: matrix, 90 degrees about z, then z + 1: p -> (-y, x, z + 1)
//   world of node 1: p -> (1 - 2y, 2 + 2x, 5 + 2z)
const char* const kTwoNodes = R"({
  "asset": {"version": "2.0"},
  "scene": 0,
  "scenes": [{"nodes": [0]}],
  "nodes": [
    {"mesh": 0, "translation": [1, 2, 3], "scale": [2, 2, 2], "children": [1]},
    {"mesh": 1, "matrix": [0, 1, 0, 0, -1, 0, 0, 0, 0, 0, 1, 0, 0, 0, 1, 1]},
    {"mesh": 0}
  ],
  "meshes": [
    {"primitives": [{"attributes": {"POSITION": 0, "COLOR_0": 3}, "indices": 1}]},
    {"primitives": [{"attributes": {"POSITION": 2}, "mode": 4}]}
  ],
  "accessors": [
    {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3"},
    {"bufferView": 1, "componentType": 5123, "count": 6, "type": "SCALAR"},
    {"bufferView": 2, "byteOffset": 12, "componentType": 5126, "count": 3, "type": "VEC3"},
    {"bufferView": 3, "componentType": 5121, "normalized": true, "count": 4, "type": "VEC4"}
  ],
  "bufferViews": [
    {"buffer": 0, "byteOffset": 0, "byteLength": 64, "byteStride": 16},
    {"buffer": 0, "byteOffset": 64, "byteLength": 12},
    {"buffer": 0, "byteOffset": 76, "byteLength": 48},
    {"buffer": 0, "byteOffset": 124, "byteLength": 16}
  ],
  "buffers": [{"byteLength": 140}]
})";

struct TwoNodesData {
  std::vector<float> quad = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
  std::vector<uint16_t> indices = {0, 1, 2, 0, 2, 3};
  std::vector<float> triangle = {9, 9, 9, 0, 0, 0, 1, 0, 0, 0, 1, 0};  // the first vertex is before the offset
  std::vector<uint8_t> rgba = {255, 0, 0, 255, 0, 255, 0, 255, 30, 60, 90, 0, 255, 255, 255, 255};

  std::string Bin() const {
    std::string bin;
    for (size_t v = 0; v < 4; ++v) {
      for (size_t k = 0; k < 3; ++k) Put(&bin, quad[3 * v + k]);
      Put(&bin, -1.0f);  // interleaved padding the stride skips
    }
    for (uint16_t i : indices) Put(&bin, i);
    for (float f : triangle) Put(&bin, f);
    for (uint8_t c : rgba) Put(&bin, c);
    return bin;
  }
};

std::string Replaced(std::string text, const std::string& from, const std::string& to) {
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

TEST(GlbRead, NodeTransformsPrimitivesAndAccessorLayouts) {
  const fs::path dir = ::articula::testing::TempDir("glb_read_nodes");
  auto mesh = ReadGlb(WriteFile(dir, "two_nodes.glb", Glb(kTwoNodes, TwoNodesData().Bin())));
  ASSERT_TRUE(mesh) << mesh.message();
  const std::vector<Eigen::Vector3f> expected = {{1, 2, 3}, {3, 2, 3}, {3, 4, 3}, {1, 4, 3},  // node 0's quad
                                                 {1, 2, 5}, {1, 4, 5}, {-1, 2, 5}};           // node 1's triangle
  ASSERT_EQ(mesh->VertexCount(), 7);
  for (size_t i = 0; i < expected.size(); ++i)
    EXPECT_LT((mesh->vertices_mm[i] - expected[i]).norm(), 1e-6) << i << ": " << mesh->vertices_mm[i].transpose();
  ASSERT_EQ(mesh->FaceCount(), 3);
  EXPECT_EQ(mesh->faces[0], Eigen::Vector3i(0, 1, 2));
  EXPECT_EQ(mesh->faces[1], Eigen::Vector3i(0, 2, 3));
  EXPECT_EQ(mesh->faces[2], Eigen::Vector3i(4, 5, 6));  // offset by the quad's 4 vertices
  EXPECT_TRUE(mesh->grey.empty());                      // the triangle has no COLOR_0

  // Without node 1 every primitive has colour: grey = round(255 * mean(r, g, b)).
  auto quad =
      ReadGlb(WriteFile(dir, "quad.glb", Glb(Replaced(kTwoNodes, R"(, "children": [1])", ""), TwoNodesData().Bin())));
  ASSERT_TRUE(quad) << quad.message();
  EXPECT_EQ(quad->grey, (std::vector<uint8_t>{85, 85, 60, 255}));

  // A mirroring scale reverses the winding, so front faces stay front faces.
  auto mirrored = ReadGlb(
      WriteFile(dir, "mirrored.glb",
                Glb(Replaced(kTwoNodes, R"("scale": [2, 2, 2])", R"("scale": [-2, 2, 2])"), TwoNodesData().Bin())));
  ASSERT_TRUE(mirrored) << mirrored.message();
  EXPECT_LT((mirrored->vertices_mm[1] - Eigen::Vector3f(-1, 2, 3)).norm(), 1e-6);
  EXPECT_EQ(mirrored->faces[0], Eigen::Vector3i(0, 2, 1));
  EXPECT_EQ(mirrored->faces[1], Eigen::Vector3i(0, 3, 2));
  EXPECT_EQ(mirrored->faces[2], Eigen::Vector3i(4, 6, 5));

  // Without scenes, the roots are the nodes that are no node's child: 0 and 2.
  std::string no_scene = Replaced(kTwoNodes, R"("scene": 0,)", "");
  no_scene = Replaced(no_scene, R"("scenes": [{"nodes": [0]}],)", "");
  auto roots = ReadGlb(WriteFile(dir, "no_scene.glb", Glb(no_scene, TwoNodesData().Bin())));
  ASSERT_TRUE(roots) << roots.message();
  EXPECT_EQ(roots->VertexCount(), 11);
  EXPECT_EQ(roots->faces.back(), Eigen::Vector3i(7, 9, 10));  // node 2's quad, last
}

TEST(GlbRead, BadFilesAreOneErrorNamingTheFile) {
  const std::string bin = TwoNodesData().Bin();
  const std::string good = Glb(kTwoNodes, bin);
  std::string bad_magic = good, version_1 = good;
  bad_magic[0] = 'G';
  SetU32(&version_1, 4, 1);
  TwoNodesData out_of_range, not_finite;
  out_of_range.indices[5] = 4;
  not_finite.triangle[4] = std::numeric_limits<float>::quiet_NaN();
  const auto json = [&](const std::string& from, const std::string& to) {
    return Glb(Replaced(kTwoNodes, from, to), bin);
  };
  struct Case {
    std::string name, bytes, message;
  };
  const std::vector<Case> cases = {
      {"magic.glb", bad_magic, "not a binary glTF"},
      {"ply.glb", "ply\nformat ascii 1.0\n", "not a binary glTF"},
      {"version.glb", version_1, "version 1, expected 2"},
      {"cut.glb", good.substr(0, good.size() - 4), "truncated"},
      {"json.glb", Glb(R"({"asset": {"version": "2.0"}, "meshes": [)", bin), "does not parse"},
      {"array.glb", Glb("[1, 2]", bin), "not a JSON object"},
      {"no_meshes.glb", Glb(R"({"asset": {"version": "2.0"}})", ""), "no triangles"},
      {"no_nodes.glb", json(R"("scenes": [{"nodes": [0]}])", R"("scenes": [{"nodes": []}])"), "no triangles"},
      {"points.glb",
       Glb(Replaced(Replaced(kTwoNodes, R"("indices": 1})", R"("indices": 1, "mode": 1})"), R"("mode": 4)",
                    R"("mode": 0)"),
           bin),
       "no triangles: the scene's primitives are of mode 0 (points), 1 (lines)"},
      {"uri.glb", json(R"("buffers": [{"byteLength": 140}])", R"("buffers": [{"byteLength": 140, "uri": "face.bin"}])"),
       "external buffers are not read; pack the file as a self-contained .glb"},
      {"data_uri.glb",
       json(R"("buffers": [{"byteLength": 140}])",
            R"("buffers": [{"byteLength": 4, "uri": "data:application/octet-stream;base64,AAAAAA=="}])"),
       "external buffers"},
      {"draco.glb",
       json(R"("asset": {"version": "2.0"},)",
            R"("asset": {"version": "2.0"}, "extensionsUsed": ["KHR_draco_mesh_compression"],
                "extensionsRequired": ["KHR_draco_mesh_compression"],)"),
       "requires the glTF extension KHR_draco_mesh_compression"},
      {"sparse.glb",
       json(R"("byteOffset": 12, "componentType": 5126, "count": 3, "type": "VEC3")",
            R"("byteOffset": 12, "componentType": 5126, "count": 3, "type": "VEC3", "sparse": {"count": 1,
               "indices": {"bufferView": 1, "componentType": 5123}, "values": {"bufferView": 2}})"),
       "sparse accessors are not read"},
      {"vec2.glb", json(R"("count": 4, "type": "VEC3")", R"("count": 4, "type": "VEC2")"), "expected FLOAT VEC3"},
      {"signed_indices.glb", json(R"("componentType": 5123)", R"("componentType": 5122)"),
       "expected UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT SCALAR"},
      {"grey_int.glb", json(R"("normalized": true, )", ""), "not normalized"},
      {"range.glb", Glb(kTwoNodes, out_of_range.Bin()), "index 5 is 4, out of range (4 vertices)"},
      {"nan.glb", Glb(kTwoNodes, not_finite.Bin()), "vertex 0 is not finite"},
      {"accessor.glb",
       json(R"("byteOffset": 12, "componentType": 5126, "count": 3)",
            R"("byteOffset": 12, "componentType": 5126, "count": 4)"),
       "do not fit in bufferViews[2]"},
      {"view.glb", json(R"("byteOffset": 124, "byteLength": 16)", R"("byteOffset": 124, "byteLength": 20)"),
       "lies outside buffers[0]"},
      {"stride.glb", json(R"("byteStride": 16)", R"("byteStride": 8)"), "byteStride 8"},
      {"buffer.glb", json(R"("buffers": [{"byteLength": 140}])", R"("buffers": [{"byteLength": 400}])"), "truncated"},
      {"no_bin.glb", Glb(kTwoNodes, "", false), "the file has none"},
      {"cycle.glb", json(R"("matrix")", R"("children": [0], "matrix")"), "reached twice"},
      {"missing_accessor.glb", json(R"("POSITION": 2})", R"("POSITION": 9})"), "accessors[9], which does not exist"},
      {"count.glb", json(R"("count": 6, "type": "SCALAR")", R"("count": 5, "type": "SCALAR")"), "not a multiple of 3"},
  };
  const fs::path dir = ::articula::testing::TempDir("glb_read_bad");
  for (const Case& c : cases) {
    auto mesh = ReadGlb(WriteFile(dir, c.name, c.bytes));
    ASSERT_FALSE(mesh) << c.name;
    EXPECT_EQ(mesh.message().rfind((dir / c.name).string() + ": ", 0), 0u) << mesh.message();
    EXPECT_NE(mesh.message().find(c.message), std::string::npos) << mesh.message();
    EXPECT_EQ(mesh.message().find('\n'), std::string::npos) << mesh.message();
  }
  EXPECT_FALSE(ReadGlb((dir / "missing.glb").string()));
}

// Every prefix of a valid file (with the header's length as written, and
// with it patched to the prefix's, so the chunks are what is cut), and the
// file with each byte changed, is an error or a consistent mesh.
TEST(GlbRead, CutOrCorruptedFilesNeverCrash) {
  const fs::path dir = ::articula::testing::TempDir("glb_read_cut");
  const std::string morph_path = (dir / "morph.glb").string();
  ASSERT_TRUE(WriteMorphGlb(SmallMorphMesh(), morph_path));
  for (const std::string& whole : {ReadFile(morph_path), Glb(kTwoNodes, TwoNodesData().Bin())}) {
    ASSERT_GT(whole.size(), 100u);
    for (size_t n = 0; n < whole.size(); ++n) {
      std::string cut = whole.substr(0, n);
      EXPECT_FALSE(ReadGlb(WriteFile(dir, "cut.glb", cut))) << n;
      if (n < 12) continue;
      SetU32(&cut, 8, static_cast<uint32_t>(n));
      auto patched = ReadGlb(WriteFile(dir, "cut.glb", cut));
      ASSERT_FALSE(patched) << n;
      EXPECT_NE(patched.message().find("cut.glb"), std::string::npos) << patched.message();
    }
    for (size_t i = 0; i < whole.size(); ++i) {
      std::string bad = whole;
      bad[i] = static_cast<char>(bad[i] ^ 0x5a);
      auto m = ReadGlb(WriteFile(dir, "bad.glb", bad));
      if (!m) continue;
      EXPECT_TRUE(m->grey.empty() || m->grey.size() == m->vertices_mm.size()) << i;
      for (const Eigen::Vector3i& f : m->faces) EXPECT_TRUE(f.minCoeff() >= 0 && f.maxCoeff() < m->VertexCount()) << i;
    }
  }
}

}  // namespace
}  // namespace articula::io
