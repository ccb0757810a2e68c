#include "support/test_paths.hpp"

namespace fmpc::testing {

std::string SharedData(const std::string& relative) {
  return std::string(FMPC_SHARED_DATA_DIR) + "/" + relative;
}

std::string SourceFile(const std::string& relative) {
  return std::string(FMPC_SOURCE_DIR) + "/" + relative;
}

}  // namespace fmpc::testing
