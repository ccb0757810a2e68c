#include "fmpc/common/text.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "fmpc/common/error.hpp"

namespace fmpc {

namespace {

// Length of the well-formed UTF-8 sequence at text[i], 0 if there is none.
std::size_t SequenceLength(std::string_view text, std::size_t i) noexcept {
  const auto byte = [&](std::size_t k) { return static_cast<unsigned char>(text[k]); };
  const unsigned char b0 = byte(i);
  if (b0 < 0x80) return 1;
  std::size_t n = 0;
  unsigned char lo = 0x80, hi = 0xBF;  // range of the second byte
  if (b0 >= 0xC2 && b0 <= 0xDF) {
    n = 2;
  } else if (b0 >= 0xE0 && b0 <= 0xEF) {
    n = 3;
    if (b0 == 0xE0) lo = 0xA0;  // no overlong forms
    if (b0 == 0xED) hi = 0x9F;  // no surrogates
  } else if (b0 >= 0xF0 && b0 <= 0xF4) {
    n = 4;
    if (b0 == 0xF0) lo = 0x90;  // no overlong forms
    if (b0 == 0xF4) hi = 0x8F;  // at most U+10FFFF
  } else {
    return 0;
  }
  if (i + n > text.size()) return 0;
  if (byte(i + 1) < lo || byte(i + 1) > hi) return 0;
  for (std::size_t k = 2; k < n; ++k) {
    if (byte(i + k) < 0x80 || byte(i + k) > 0xBF) return 0;
  }
  return n;
}

}  // namespace

std::string_view WithoutBom(std::string_view text) noexcept {
  return text.substr(0, kUtf8Bom.size()) == kUtf8Bom ? text.substr(kUtf8Bom.size()) : text;
}

std::size_t InvalidUtf8At(std::string_view text) noexcept {
  for (std::size_t i = 0; i < text.size();) {
    const std::size_t n = SequenceLength(text, i);
    if (n == 0) return i;
    i += n;
  }
  return std::string_view::npos;
}

std::string EchoText(std::string_view text, std::size_t limit) {
  std::string out;
  std::size_t chars = 0;
  for (std::size_t i = 0; i < text.size(); ++chars) {
    if (chars == limit) {
      out += "\xE2\x80\xA6";  // …
      break;
    }
    const std::size_t n = SequenceLength(text, i);
    const auto b0 = static_cast<unsigned char>(text[i]);
    char escaped[8];
    if (n == 0 || (n == 1 && (b0 < 0x20 || b0 == 0x7F))) {
      std::snprintf(escaped, sizeof(escaped), "\\x%02x", b0);
      out += escaped;
      ++i;
    } else if (n == 2 && b0 == 0xC2 && static_cast<unsigned char>(text[i + 1]) <= 0x9F) {
      std::snprintf(escaped, sizeof(escaped), "\\u%04x",
                    static_cast<unsigned char>(text[i + 1]));  // a C1 control
      out += escaped;
      i += 2;
    } else {
      out.append(text.substr(i, n));
      i += n;
    }
  }
  return out;
}

std::string ReadInputFile(const std::string& path, std::string_view what, std::uintmax_t limit) {
  namespace fs = std::filesystem;
  const InputLocation at{path, 0, ""};
  const std::string expected = "a readable " + std::string(what);
  const std::string bounded = "a " + std::string(what) + " of at most " +
                              (limit % (1u << 20) == 0 ? std::to_string(limit >> 20) + " MiB"
                                                       : std::to_string(limit) + " bytes");
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (!fs::exists(status)) ThrowInputError(at, expected, "no such file");
  if (!fs::is_regular_file(status)) {
    ThrowInputError(
        at, "a regular " + std::string(what),
        fs::is_directory(status) ? "a folder" : "a special file (device, FIFO, socket)");
  }
  const std::uintmax_t size = fs::file_size(path, ec);
  if (ec) ThrowInputError(at, expected, "a file whose size cannot be read");
  if (size > limit) ThrowInputError(at, bounded, std::to_string(size) + " bytes");
  std::ifstream in(path, std::ios::binary);
  if (!in) ThrowInputError(at, expected, "a file that cannot be opened (no permission)");
  // Read at most `size` bytes: a file growing meanwhile is refused, not followed.
  std::string text(static_cast<std::size_t>(size), '\0');
  in.read(text.data(), static_cast<std::streamsize>(size));
  if (in.bad() || static_cast<std::uintmax_t>(in.gcount()) != size) {
    ThrowInputError(at, expected, "a read error or a file that shrank while read");
  }
  if (in.peek() != std::char_traits<char>::eof()) {
    ThrowInputError(at, expected, "a file that grew while read");
  }
  return text;
}

}  // namespace fmpc
