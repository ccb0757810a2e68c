// Shared by the libFuzzer targets (tests/fuzz): the readers take file paths,
// so an input is first written to a file in a per-process temporary folder.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace fmpc::fuzz {

/// Writes `size` bytes at `data` to `<tmp>/<name>` (the folder made once per
/// process under $TMPDIR or /tmp) and returns that path.
std::string WriteInputFile(const std::uint8_t* data, std::size_t size, const std::string& name);

/// `text` split at '\n' (a last empty piece dropped).
std::vector<std::string> Lines(std::string_view text);

}  // namespace fmpc::fuzz
