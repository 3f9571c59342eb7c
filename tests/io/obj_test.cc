// OBJ targets: polygons split into fans, negative and slashed indices,
// everything else skipped; a corner past the vertices or a face without
// three corners is one error naming the line.
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "pipeline/io/obj.h"

namespace articula::io {
namespace {

namespace fs = std::filesystem;

fs::path Write(const std::string& name, const std::string& text) {
  const fs::path p = fs::temp_directory_path() / ("articula_obj_" + name);
  std::ofstream(p) << text;
  return p;
}

TEST(Obj, QuadsBecomeFansAndIndicesMayBeNegativeOrSlashed) {
  const fs::path p = Write("quad.obj",
                           "# a quad and a triangle\nmtllib x.mtl\nv 0 0 0\nv 1 0 0 0.5 0.5 0.5\nv 1 1 0\nv 0 1 0\n"
                           "vn 0 0 1\nvt 0 0\ng face\nf 1/1/1 2/1/1 3/1/1 4/1/1\nf -4//1 -2//1 -1//1\n");
  auto m = ReadObj(p.string());
  ASSERT_TRUE(m) << m.message();
  ASSERT_EQ(m->vertices_mm.size(), 4u);
  ASSERT_EQ(m->faces.size(), 3u);
  EXPECT_EQ(m->faces[0], Eigen::Vector3i(0, 1, 2));
  EXPECT_EQ(m->faces[1], Eigen::Vector3i(0, 2, 3));
  EXPECT_EQ(m->faces[2], Eigen::Vector3i(0, 2, 3));
  EXPECT_FLOAT_EQ(m->vertices_mm[1].x(), 1);
}

TEST(Obj, BadFilesAreOneErrorNamingTheLine) {
  struct Case {
    const char *name, *text, *message;
  };
  for (const Case& c : {Case{"past.obj", "v 0 0 0\nv 1 0 0\nf 1 2 3\n", "past.obj:3"},
                        Case{"two.obj", "v 0 0 0\nv 1 0 0\nf 1 2\n", "at least three corners"},
                        Case{"nan.obj", "v 0 nan 0\n", "three finite coordinates"},
                        Case{"word.obj", "v 0 0 0\nf a b c\n", "expected a vertex index"},
                        Case{"nofaces.obj", "v 0 0 0\n", "no faces"},
                        Case{"text.obj", "hello\n", "no vertices"}}) {
    auto m = ReadObj(Write(c.name, c.text).string());
    ASSERT_FALSE(m) << c.name;
    EXPECT_NE(m.message().find(c.message), std::string::npos) << m.message();
  }
  EXPECT_FALSE(ReadObj("/nonexistent/x.obj"));
}

}  // namespace
}  // namespace articula::io
