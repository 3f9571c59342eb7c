// Where tests find the shared material (../shared beside the repository) and
// the built CLI. A test needing shared data skips with a message when it is
// absent: a user's fresh clone has no ../shared; CI always has it.
#pragma once

#include <filesystem>
#include <string>

#include <gtest/gtest.h>

namespace articula::testing {

inline std::filesystem::path SharedDir() { return ARTICULA_SHARED_DIR; }
inline std::filesystem::path SlstudioDir() { return SharedDir() / "data" / "slstudio"; }
inline bool HaveSlstudio() { return std::filesystem::is_regular_file(SlstudioDir() / "calibration.xml"); }

inline std::filesystem::path TempDir(const std::string& name) {
  auto dir = std::filesystem::path(::testing::TempDir()) / ("articula_" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace articula::testing

#define ARTICULA_REQUIRE_SLSTUDIO()                                                             \
  do {                                                                                          \
    if (!::articula::testing::HaveSlstudio())                                                   \
      GTEST_SKIP() << "shared SLStudio data not found at " << ::articula::testing::SlstudioDir() \
                   << " (tests read it from ../shared beside the repository)";                 \
  } while (0)
