#pragma once
// Where tests find the repository, the build tree and the shared reference data.
#include <filesystem>
#include <string>

namespace ballast::test {

inline std::filesystem::path source_dir() { return BALLAST_SOURCE_DIR; }
inline std::filesystem::path binary_dir() { return BALLAST_BINARY_DIR; }
/// ../shared/data beside the repository (Ouster captures, TSPLIB). Never written.
inline std::filesystem::path shared_data_dir() { return BALLAST_SHARED_DATA_DIR; }

/// A fresh, empty directory for one test, removed when the object dies.
class TempDir {
 public:
  explicit TempDir(const std::string& tag = "test");
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }
  /// Writes `text` to `name` inside the directory and returns its path.
  std::filesystem::path write(const std::string& name, const std::string& text) const;

 private:
  std::filesystem::path path_;
};

}  // namespace ballast::test
