// numpy's .npz archive (what numpy.savez_compressed writes and numpy.load
// reads): a zip file holding one NAME.npy file per array (npy format 1.0,
// little-endian, 1-D, C order). Entries are deflated with zlib when the build
// found it (FMPC_HAVE_ZLIB), stored uncompressed otherwise; numpy reads both.
// No Zip64: every entry and the archive stay below 4 GiB, at most 65535 arrays.
#pragma once

#include <cstddef>
#include <span>
#include <string>

namespace fmpc::io {

/// One 1-D array: `length` elements of numpy type `dtype` ("<f8", "<i4",
/// "<U17", ...) as raw little-endian bytes.
struct NpyArray {
  std::string name;   ///< the key in numpy.load(...) (no ".npy")
  std::string dtype;  ///< numpy array-protocol type string
  std::size_t length = 0;
  std::string bytes;  ///< length x itemsize bytes
};

/// True when WriteNpz compresses (deflate), false when it stores.
[[nodiscard]] bool NpzCompressed() noexcept;

/// The .npy file of one array (header padded to a multiple of 64 bytes).
[[nodiscard]] std::string NpyFile(const NpyArray& array);

/// Writes `arrays` as an .npz archive to `path`, atomically. Throws
/// std::runtime_error if it cannot write or an entry passes the zip limits.
void WriteNpz(const std::string& path, std::span<const NpyArray> arrays);

}  // namespace fmpc::io
