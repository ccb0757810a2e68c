#include "fmpc/scenario/npz.hpp"

#include <array>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <vector>

#include "fmpc/io/files.hpp"

#if FMPC_HAVE_ZLIB
#include <zlib.h>
#endif

namespace fmpc::io {

namespace {

constexpr std::size_t kNpyAlignment = 64;   // numpy pads the header to this
constexpr std::uint16_t kZipVersion = 20;   // 2.0: deflate
constexpr std::uint16_t kZipDate = 0x0021;  // 1980-01-01 (no time stamps: reproducible)
constexpr std::uint32_t kZipLimit = 0xFFFFFFFFU;

void Put16(std::string& out, std::uint32_t v) {
  out += static_cast<char>(v & 0xFFU);
  out += static_cast<char>((v >> 8) & 0xFFU);
}
void Put32(std::string& out, std::uint32_t v) {
  Put16(out, v & 0xFFFFU);
  Put16(out, v >> 16);
}

#if !FMPC_HAVE_ZLIB
// CRC-32 (ISO 3309, the zip checksum), bitwise table.
std::uint32_t Crc32(const std::string& data) {
  static const std::array<std::uint32_t, 256> table = [] {
    std::array<std::uint32_t, 256> t{};
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1U) != 0 ? 0xEDB88320U ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  std::uint32_t c = 0xFFFFFFFFU;
  for (const char ch : data) c = table[(c ^ static_cast<unsigned char>(ch)) & 0xFFU] ^ (c >> 8);
  return c ^ 0xFFFFFFFFU;
}
#endif

struct Entry {
  std::uint32_t crc = 0, compressed = 0, size = 0;
  std::uint16_t method = 0;  // 0 stored, 8 deflate
  std::string data;          // as written
};

Entry Pack(const std::string& file, const std::string& name) {
  if (file.size() >= kZipLimit) throw std::runtime_error(name + ": array too large for npz");
  Entry e;
  e.size = static_cast<std::uint32_t>(file.size());
#if FMPC_HAVE_ZLIB
  e.crc = static_cast<std::uint32_t>(
      crc32(0L, reinterpret_cast<const Bytef*>(file.data()), static_cast<uInt>(file.size())));
  z_stream zs{};
  // Raw deflate (no zlib header), as zip wants: window bits -15.
  if (deflateInit2(&zs, Z_DEFAULT_COMPRESSION, Z_DEFLATED, -15, 8, Z_DEFAULT_STRATEGY) != Z_OK) {
    throw std::runtime_error(name + ": zlib deflateInit2 failed");
  }
  e.data.resize(deflateBound(&zs, static_cast<uLong>(file.size())));
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(file.data()));
  zs.avail_in = static_cast<uInt>(file.size());
  zs.next_out = reinterpret_cast<Bytef*>(e.data.data());
  zs.avail_out = static_cast<uInt>(e.data.size());
  const int rc = deflate(&zs, Z_FINISH);
  e.data.resize(zs.total_out);
  deflateEnd(&zs);
  if (rc != Z_STREAM_END) throw std::runtime_error(name + ": zlib deflate failed");
  e.method = 8;
#else
  e.crc = Crc32(file);
  e.data = file;
  e.method = 0;
#endif
  e.compressed = static_cast<std::uint32_t>(e.data.size());
  return e;
}

// The fields local and central headers share, from "version needed" on.
void PutCommon(std::string& out, const Entry& e, const std::string& name) {
  Put16(out, kZipVersion);
  Put16(out, 0);  // flags
  Put16(out, e.method);
  Put16(out, 0);  // time
  Put16(out, kZipDate);
  Put32(out, e.crc);
  Put32(out, e.compressed);
  Put32(out, e.size);
  Put16(out, static_cast<std::uint32_t>(name.size()));
  Put16(out, 0);  // extra field length
}

}  // namespace

bool NpzCompressed() noexcept { return FMPC_HAVE_ZLIB != 0; }

std::string NpyFile(const NpyArray& a) {
  std::string header = "{'descr': '" + a.dtype + "', 'fortran_order': False, 'shape': (" +
                       std::to_string(a.length) + ",), }";
  const std::size_t fixed = 10;  // magic (6), version (2), header length (2)
  const std::size_t total =
      (fixed + header.size() + 1 + kNpyAlignment - 1) / kNpyAlignment * kNpyAlignment;
  header.append(total - fixed - header.size() - 1, ' ');
  header += '\n';
  std::string out = "\x93NUMPY";
  out += '\x01';
  out += '\x00';
  Put16(out, static_cast<std::uint32_t>(header.size()));
  out += header;
  out += a.bytes;
  return out;
}

void WriteNpz(const std::string& path, std::span<const NpyArray> arrays) {
  if (arrays.size() >= std::numeric_limits<std::uint16_t>::max()) {
    throw std::runtime_error(path + ": too many arrays for npz");
  }
  AtomicFile file(path);
  std::string central;
  std::uint64_t offset = 0;
  for (const NpyArray& a : arrays) {
    const std::string name = a.name + ".npy";
    const Entry e = Pack(NpyFile(a), path + ": " + a.name);
    if (offset >= kZipLimit) throw std::runtime_error(path + ": archive too large for npz");
    std::string local;
    Put32(local, 0x04034b50U);
    PutCommon(local, e, name);
    local += name;
    file.Write(local);
    file.Write(e.data);
    Put32(central, 0x02014b50U);
    Put16(central, kZipVersion);  // version made by
    PutCommon(central, e, name);
    Put16(central, 0);  // comment length
    Put16(central, 0);  // disk number
    Put16(central, 0);  // internal attributes
    Put32(central, 0);  // external attributes
    Put32(central, static_cast<std::uint32_t>(offset));
    central += name;
    offset += local.size() + e.data.size();
  }
  if (offset + central.size() >= kZipLimit) {
    throw std::runtime_error(path + ": archive too large for npz");
  }
  std::string end;
  Put32(end, 0x06054b50U);
  Put16(end, 0);  // this disk
  Put16(end, 0);  // disk of the central directory
  Put16(end, static_cast<std::uint32_t>(arrays.size()));
  Put16(end, static_cast<std::uint32_t>(arrays.size()));
  Put32(end, static_cast<std::uint32_t>(central.size()));
  Put32(end, static_cast<std::uint32_t>(offset));
  Put16(end, 0);  // comment length
  file.Write(central);
  file.Write(end);
  file.Commit();
}

}  // namespace fmpc::io
