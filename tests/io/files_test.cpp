#include "fmpc/io/files.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>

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

}  // namespace
}  // namespace fmpc::io
