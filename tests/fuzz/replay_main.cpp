// main() of the replay binaries (normal builds, no libFuzzer): feeds each
// file named on the command line, or each file in a named folder, to the
// target's LLVMFuzzerTestOneInput once, so that ctest runs the committed
// seeds and every regression input under g++ and the sanitizer build too.
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "fmpc/common/error.hpp"
#include "fmpc/common/text.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

int main(int argc, char** argv) {
  std::vector<std::filesystem::path> files;
  for (int i = 1; i < argc; ++i) {
    const std::filesystem::path arg(argv[i]);
    if (std::filesystem::is_directory(arg)) {
      for (const auto& entry : std::filesystem::directory_iterator(arg)) {
        if (entry.is_regular_file()) files.push_back(entry.path());
      }
    } else {
      files.push_back(arg);
    }
  }
  for (const auto& file : files) {
    std::string bytes;
    try {
      bytes = fmpc::ReadInputFile(file.string(), "fuzz input");
    } catch (const fmpc::InputError& e) {
      std::fprintf(stderr, "replay: %s\n", e.what());
      return 1;
    }
    LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
  }
  std::printf("replay: %zu inputs, no failure\n", files.size());
  return 0;
}
