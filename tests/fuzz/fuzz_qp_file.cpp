// libFuzzer target: a QP problem file (the Maros-Meszaros text format,
// qp::ParseQpProblem), the reader behind `fmpc qp FILE`.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "fmpc/common/error.hpp"
#include "fmpc/qp/problem_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    (void)fmpc::qp::ParseQpProblem(std::string_view(reinterpret_cast<const char*>(data), size),
                                   "fuzz.txt");
  } catch (const fmpc::InputError&) {
  }
  return 0;
}
