// Finding shipped data files and writing outputs atomically.
#pragma once

#include <cstdio>
#include <string>
#include <string_view>

namespace fmpc::io {

/// The folder holding the shipped scenarios/, vehicles/, tracks/ and python/,
/// the first of:
/// 1. $FMPC_DATA_DIR, if set and not empty;
/// 2. <exe>/../share/fmpc, if it holds scenarios/ (an installed `fmpc`, also
///    after its prefix was moved, e.g. `cmake --install --prefix`);
/// 3. the source tree fmpc was built from, if the running executable lies in
///    that build tree (the tool, tests and benchmarks of a build);
/// 4. the configured install location <CMAKE_INSTALL_PREFIX>/share/fmpc
///    (any other program linking an installed fmpc), whether or not it exists.
/// Never throws; a missing folder shows up when a file in it is resolved.
std::string DataDir();

/// Resolves a file named in a scenario. `name` is tried as given (absolute,
/// or relative to the current directory), then relative to `base_dir` (the
/// folder of the file that named it), then as DataDir()/<name>, then as
/// DataDir()/<subdir>/<name> with and without `extension` (so
/// `path.file: tracks/Monza.csv` and `vehicle: c_class` find the shipped files
/// from any folder). Throws InputError naming `key` and every place
/// tried when none exists (plus the names shipped in DataDir()/<subdir> and,
/// when one is within an edit distance of max(2, length / 3), "did you mean
/// 'NAME'?"), or when the path found is not UTF-8 text.
std::string ResolveDataFile(const std::string& name, const std::string& base_dir,
                            const std::string& subdir, const std::string& extension,
                            const std::string& key);

/// Folder part of a path ("." when there is none).
std::string DirName(const std::string& path);

/// A file written under a temporary name in the same folder and renamed to
/// its final name by Commit(); destroyed uncommitted, the temporary is
/// removed, so readers never see a half-written file.
class AtomicFile {
 public:
  /// Opens `<path>.tmp-<pid>` for writing; throws std::runtime_error on failure.
  explicit AtomicFile(std::string path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  [[nodiscard]] std::FILE* handle() const { return file_; }
  void Write(std::string_view text);
  /// Flushes, closes and renames; throws std::runtime_error on failure.
  void Commit();

 private:
  std::string path_;
  std::string temp_;
  std::FILE* file_ = nullptr;
};

/// AtomicFile in one call.
void WriteFileAtomic(const std::string& path, std::string_view content);

}  // namespace fmpc::io
