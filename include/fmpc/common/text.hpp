// Input text: UTF-8 validity, a leading byte-order mark, and how a message
// echoes text it was given (docs/cli.md, "Input rules").
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace fmpc {

/// The UTF-8 byte-order mark (U+FEFF as EF BB BF).
inline constexpr std::string_view kUtf8Bom = "\xEF\xBB\xBF";

/// `text` without one leading UTF-8 byte-order mark (unchanged if it has none).
[[nodiscard]] std::string_view WithoutBom(std::string_view text) noexcept;

/// Byte offset of the first byte of `text` that does not start a well-formed
/// UTF-8 sequence (RFC 3629: no overlong forms, no surrogates, at most
/// U+10FFFF), or std::string_view::npos if all of `text` is valid UTF-8.
[[nodiscard]] std::size_t InvalidUtf8At(std::string_view text) noexcept;

/// Most characters of input a message echoes; longer text is cut with "…".
inline constexpr std::size_t kEchoLimit = 80;

/// `text` as a message shows it, safe on a terminal: the control characters
/// (U+0000-U+001F, U+007F-U+009F) and every byte that is not part of valid
/// UTF-8 are written as `\xNN` (C1 controls as `\u0080`…`\u009f`); after
/// `limit` characters (code points, an escape counting as one) the rest is
/// replaced by "…". Idempotent on its own output (for limit > the output's length).
[[nodiscard]] std::string EchoText(std::string_view text, std::size_t limit = kEchoLimit);

/// Largest input file any reader accepts (scenario and vehicle YAML, track
/// CSV, QP problem files): 64 MiB. A larger file is refused before it is read.
inline constexpr std::uintmax_t kMaxInputFileBytes = std::uintmax_t{64} << 20;

/// The whole content of the input file `path` (bytes, unchanged). `what` names
/// the kind of file for the message, e.g. "QP problem file". Throws InputError
/// naming `path` when it does not exist or cannot be read, when it is not a
/// regular file (a folder, /dev/zero, a FIFO: checked after following
/// symlinks, before reading), or when it is larger than `limit` bytes (checked
/// before reading; the message names the limit).
[[nodiscard]] std::string ReadInputFile(const std::string& path, std::string_view what,
                                        std::uintmax_t limit = kMaxInputFileBytes);

}  // namespace fmpc
