// Viseme tables (pipeline/speech/viseme_table.h): the built-in ones and
// what a bad table file is told.
#include "pipeline/speech/viseme_table.h"

#include <cstdio>
#include <fstream>

#include <gtest/gtest.h>

#include "pipeline/speech/arpabet.h"

namespace articula::speech {
namespace {

TEST(VisemeTable, OneClassPerPhoneByDefault) {
  auto t = VisemeTable::Load("phones");
  ASSERT_TRUE(t) << t.message();
  EXPECT_EQ(t->classes().size(), 40u);  // 39 phones and silence
  for (const char* p : kArpabetPhones) EXPECT_EQ(t->ClassName(t->ClassOf(p)), p);
  EXPECT_EQ(t->ClassName(t->ClassOf("SIL")), "SIL");
  EXPECT_EQ(t->ClassOf("XX"), -1);
}

TEST(VisemeTable, FifteenLipSyncShapes) {
  auto t = VisemeTable::Load("lipsync15");
  ASSERT_TRUE(t) << t.message();
  EXPECT_EQ(t->classes().size(), 15u);
  // The lips close for all three bilabials and touch the teeth for f and v.
  EXPECT_EQ(t->ClassOf("P"), t->ClassOf("B"));
  EXPECT_EQ(t->ClassOf("P"), t->ClassOf("M"));
  EXPECT_EQ(t->ClassName(t->ClassOf("M")), "PP");
  EXPECT_EQ(t->ClassName(t->ClassOf("V")), "FF");
  EXPECT_EQ(t->ClassName(t->ClassOf("SIL")), "sil");
  EXPECT_NE(t->ClassOf("UW"), t->ClassOf("IY"));  // rounded and spread
}

std::string WriteTemp(const std::string& text) {
  const std::string path = ::testing::TempDir() + "/visemes_" + std::to_string(std::rand()) + ".tsv";
  std::ofstream(path) << text;
  return path;
}

TEST(VisemeTable, ATableFile) {
  std::string text = "# two classes: lips closed or not\n";
  for (const char* p : kArpabetPhones)
    text += std::string(p) + "\t" + (std::string(p) == "P" || std::string(p) == "B" || std::string(p) == "M" ? "closed" : "open") + "\n";
  text += "SIL\tclosed\n";
  const std::string path = WriteTemp(text);
  auto t = VisemeTable::Load(path);
  ASSERT_TRUE(t) << t.message();
  EXPECT_EQ(t->classes(), (std::vector<std::string>{"open", "closed"}));
  EXPECT_EQ(t->ClassName(t->ClassOf("B")), "closed");
  std::remove(path.c_str());
}

TEST(VisemeTable, BadTablesAreNamed) {
  auto missing = VisemeTable::Parse("AA\ta\n", "t.tsv");
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.message().find("no class for AE"), std::string::npos) << missing.message();
  auto twice = VisemeTable::Parse("AA\ta\nAA\tb\n", "t.tsv");
  ASSERT_FALSE(twice);
  EXPECT_NE(twice.message().find("t.tsv:2: 'AA' is given twice"), std::string::npos) << twice.message();
  auto unknown = VisemeTable::Parse("QQ\ta\n", "t.tsv");
  ASSERT_FALSE(unknown);
  EXPECT_NE(unknown.message().find("'QQ' is not an ARPAbet phone"), std::string::npos) << unknown.message();
  auto shape = VisemeTable::Parse("AA a b\n", "t.tsv");
  ASSERT_FALSE(shape);
  EXPECT_NE(shape.message().find("expected \"PHONE<TAB>CLASS\""), std::string::npos) << shape.message();
  auto file = VisemeTable::Load("/nonexistent.tsv");
  ASSERT_FALSE(file);
  EXPECT_NE(file.message().find("phones, lipsync15"), std::string::npos) << file.message();
}

}  // namespace
}  // namespace articula::speech
