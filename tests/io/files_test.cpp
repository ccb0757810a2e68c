#include "fmpc/io/files.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>

#include "fmpc/common/error.hpp"

namespace fmpc::io {
namespace {

// Sets or unsets FMPC_DATA_DIR for one test and restores it after.
class DataDirEnv {
 public:
  explicit DataDirEnv(const char* value) {
    if (const char* old = std::getenv("FMPC_DATA_DIR")) old_ = old;
    if (value != nullptr) {
      ::setenv("FMPC_DATA_DIR", value, 1);
    } else {
      ::unsetenv("FMPC_DATA_DIR");
    }
  }
  ~DataDirEnv() {
    if (old_) {
      ::setenv("FMPC_DATA_DIR", old_->c_str(), 1);
    } else {
      ::unsetenv("FMPC_DATA_DIR");
    }
  }
  DataDirEnv(const DataDirEnv&) = delete;
  DataDirEnv& operator=(const DataDirEnv&) = delete;

 private:
  std::optional<std::string> old_;
};

// This test binary lies in the build tree, so without FMPC_DATA_DIR it reads
// the source tree's data (the installed case is tested by install_consumer).
TEST(DataDir, BuildTreeBinaryFindsTheSourceTree) {
  const DataDirEnv env(nullptr);
  EXPECT_TRUE(std::filesystem::equivalent(DataDir(), FMPC_SOURCE_DIR));
}

TEST(DataDir, EnvironmentOverrides) {
  const DataDirEnv env("/somewhere/else");
  EXPECT_EQ(DataDir(), "/somewhere/else");
}

TEST(DataDir, EmptyEnvironmentIsIgnored) {
  const DataDirEnv env("");
  EXPECT_TRUE(std::filesystem::equivalent(DataDir(), FMPC_SOURCE_DIR));
}

// Issue 15 item 2: a found file's path is echoed into summary.json (the
// scenario's name, vehicle_file, path.file), so it must be UTF-8 text.
TEST(ResolveDataFile, RejectsAPathThatIsNotUtf8) {
  const std::string dir = ::testing::TempDir() + "/caf\xE9";
  std::filesystem::create_directories(dir);
  std::ofstream(dir + "/s.yaml") << "name: x\n";
  try {
    (void)ResolveDataFile(dir + "/s.yaml", "", "scenarios", ".yaml", "SCENARIO");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("SCENARIO: expected a file path in UTF-8"));
    EXPECT_THAT(e.what(), ::testing::HasSubstr("caf\\xe9/s.yaml'"));
  }
  EXPECT_THROW((void)ResolveDataFile("s.yaml", dir, "tracks", ".csv", "path.file"), InputError);
}

}  // namespace
}  // namespace fmpc::io
