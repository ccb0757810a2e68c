#include "fmpc/io/files.hpp"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <system_error>
#include <vector>

#include "fmpc/common/error.hpp"
#include "fmpc/common/text.hpp"

namespace fmpc::io {

namespace fs = std::filesystem;

namespace {

// True when `path` lies inside the folder `dir` (both made absolute, with
// symlinks resolved as far as they exist).
bool IsInside(const fs::path& path, const fs::path& dir) {
  std::error_code path_ec, dir_ec;
  const fs::path rel =
      fs::weakly_canonical(path, path_ec).lexically_relative(fs::weakly_canonical(dir, dir_ec));
  return !path_ec && !dir_ec && !rel.empty() && *rel.begin() != "..";
}

// A found file's path, which must be UTF-8 text: it is echoed into summary.json.
std::string Found(const fs::path& path, const std::string& key) {
  std::string text = path.string();
  if (InvalidUtf8At(text) != std::string_view::npos) {
    ThrowInputError({"", 0, key}, "a file path in UTF-8 (it is written into summary.json)",
                    Quoted(text));
  }
  return text;
}

// Levenshtein distance, case-insensitive (ASCII).
std::size_t EditDistance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const bool same = std::tolower(static_cast<unsigned char>(a[i - 1])) ==
                        std::tolower(static_cast<unsigned char>(b[j - 1]));
      const std::size_t next = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (same ? 0 : 1)});
      diagonal = row[j];
      row[j] = next;
    }
  }
  return row[b.size()];
}

// "; did you mean 'NAME'?; shipped KIND: A, B" for a name not found: the shipped
// names in DataDir()/subdir (files ending in `extension`, without it), the
// closest suggested when its edit distance is at most max(2, length / 3).
std::string ShippedHint(const std::string& name, const std::string& subdir,
                        const std::string& extension) {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(fs::path(DataDir()) / subdir, ec)) {
    if (entry.path().extension() == extension) names.push_back(entry.path().stem().string());
  }
  if (names.empty()) return "";
  std::sort(names.begin(), names.end());
  const std::string stem = fs::path(name).stem().string();
  std::string best, list;
  std::size_t best_distance = std::max<std::size_t>(2, stem.size() / 3) + 1;
  for (const std::string& n : names) {
    const std::size_t d = EditDistance(stem, n);
    if (d < best_distance) best_distance = d, best = n;
    list += (list.empty() ? "" : ", ") + n;
  }
  return (best.empty() ? "" : "; did you mean '" + best + "'?") + "; shipped " + subdir + ": " +
         list;
}

}  // namespace

std::string DataDir() {
  if (const char* env = std::getenv("FMPC_DATA_DIR"); env != nullptr && env[0] != '\0') {
    return env;
  }
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    // An installed tool, wherever its prefix was moved: <prefix>/bin/<exe>.
    const fs::path beside = exe.parent_path().parent_path() / "share" / "fmpc";
    if (fs::is_directory(beside / "scenarios", ec)) return beside.string();
    // A binary of this build tree (the tool, tests, benchmarks).
    if (IsInside(exe, FMPC_BUILD_DIR)) return FMPC_SOURCE_DATA_DIR;
  }
  // Any other program linking an installed fmpc.
  return FMPC_INSTALL_DATA_DIR;
}

std::string DirName(const std::string& path) {
  const fs::path parent = fs::path(path).parent_path();
  return parent.empty() ? std::string(".") : parent.string();
}

std::string ResolveDataFile(const std::string& name, const std::string& base_dir,
                            const std::string& subdir, const std::string& extension,
                            const std::string& key) {
  std::error_code ec;
  std::string tried;
  auto try_path = [&](const fs::path& p) {
    tried += (tried.empty() ? "" : ", ") + p.string();
    return fs::is_regular_file(p, ec);
  };
  const fs::path given(name);
  if (try_path(given)) return Found(given, key);
  if (given.is_relative()) {
    if (!base_dir.empty() && try_path(fs::path(base_dir) / given)) {
      return Found(fs::path(base_dir) / given, key);
    }
    // In the shipped data: as named from the data folder (tracks/Monza.csv),
    // then inside the kind's subfolder (Monza.csv, c_class).
    const fs::path from_data = fs::path(DataDir()) / given;
    if (try_path(from_data)) return Found(from_data, key);
    const fs::path shipped = fs::path(DataDir()) / subdir / given;
    if (try_path(shipped)) return Found(shipped, key);
    if (!extension.empty()) {
      fs::path with_ext = shipped;
      with_ext += extension;
      if (try_path(with_ext)) return Found(with_ext, key);
    }
  }
  ThrowInputError({"", 0, key}, "an existing file (tried " + tried + ")",
                  Quoted(name) + (extension.empty() ? "" : ShippedHint(name, subdir, extension)));
}

AtomicFile::AtomicFile(std::string path) : path_(std::move(path)) {
  temp_ = path_ + ".tmp-" + std::to_string(::getpid());
  file_ = std::fopen(temp_.c_str(), "wb");
  if (file_ == nullptr) {
    throw std::runtime_error("cannot write " + temp_ + ": " +
                             std::system_category().message(errno));
  }
}

AtomicFile::~AtomicFile() {
  if (file_ != nullptr) {
    std::fclose(file_);
    std::remove(temp_.c_str());
  }
}

void AtomicFile::Write(std::string_view text) {
  if (std::fwrite(text.data(), 1, text.size(), file_) != text.size()) {
    throw std::runtime_error("cannot write " + temp_);
  }
}

void AtomicFile::Commit() {
  const bool ok = std::fflush(file_) == 0 && std::fclose(file_) == 0;
  file_ = nullptr;
  if (!ok || std::rename(temp_.c_str(), path_.c_str()) != 0) {
    std::remove(temp_.c_str());
    throw std::runtime_error("cannot write " + path_);
  }
}

void WriteFileAtomic(const std::string& path, std::string_view content) {
  AtomicFile file(path);
  file.Write(content);
  file.Commit();
}

}  // namespace fmpc::io
