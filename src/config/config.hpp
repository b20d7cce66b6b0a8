#pragma once
// Configuration loading on yaml-cpp. Every error names the file, the key path, the line and the
// reason, e.g.
//   config/flight.yaml:12:3: map.resolution_m: must be in [0.01, 1] (got 0)
// A reader collects all errors of a file instead of stopping at the first, so a person fixes them
// in one pass. Unknown keys are errors too (a typo must not silently fall back to a default).
//
// Usage:
//   auto doc = config::Document::load("flight.yaml");            // Result<Document>
//   config::Reader r(*doc);
//   auto map = r.root().section("map");
//   double res = map.required<double>("resolution_m", config::Range{0.01, 1.0});
//   int threads = map.optional<std::int64_t>("threads", 1, config::Range{1, 8});
//   r.root().reject_unknown_keys();   // recursively, over every section that was read
//   if (!r.ok()) { print r.errors(); }
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <yaml-cpp/yaml.h>

#include "core/result.hpp"

namespace ballast::config {

/// One problem found in a configuration file.
struct Issue {
  std::string file;      ///< the file name as given, or "<string>" for in-memory text
  std::string key_path;  ///< dotted path, with [i] for sequence items, e.g. "compartments[2].size_m"
  int line = 0;          ///< 1-based; 0 when unknown
  int column = 0;        ///< 1-based; 0 when unknown
  std::string reason;
  [[nodiscard]] std::string message() const;  ///< "file:line:col: key.path: reason"
};

/// Inclusive numeric range constraint. Non-finite numbers are always refused.
struct Range {
  double min = -1e300;
  double max = 1e300;
};

/// A parsed YAML file (or string) with its name, ready to be read with a Reader.
class Document {
 public:
  /// Loads and parses a file. Errors: missing/unreadable file, YAML syntax error (with line).
  static Result<Document> load(const std::string& path);
  /// Parses text; `name` stands in for the file name in messages.
  static Result<Document> parse(const std::string& text, const std::string& name = "<string>");

  [[nodiscard]] const std::string& name() const { return name_; }
  [[nodiscard]] const YAML::Node& root() const { return root_; }

 private:
  Document(std::string name, YAML::Node root) : name_(std::move(name)), root_(std::move(root)) {}
  std::string name_;
  YAML::Node root_;
};

class Reader;

/// A mapping inside a document, addressed by its key path. Reading a key marks it as known;
/// `reject_unknown_keys` reports every key that no read asked for.
class Section {
 public:
  /// A required key: double, std::int64_t, int, bool, std::string, std::vector<double> or
  /// std::vector<std::string>. On error the issue is recorded and a zero/empty value is returned.
  template <class T>
  T required(std::string_view key, const Range& range = {});
  /// An optional key with a default. A present key of the wrong type or range is still an error.
  template <class T>
  T optional(std::string_view key, T default_value, const Range& range = {});
  /// A required string that must be one of `choices`.
  std::string required_choice(std::string_view key, const std::vector<std::string>& choices);
  std::string optional_choice(std::string_view key, std::string default_value, const std::vector<std::string>& choices);

  /// A required fixed-size vector of numbers, e.g. size_m: [4.0, 3.5, 3.0].
  Eigen::Vector3d required_vec3(std::string_view key, const Range& range = {});
  Eigen::Vector3d optional_vec3(std::string_view key, const Eigen::Vector3d& default_value, const Range& range = {});

  /// A required nested mapping. A missing or non-mapping node is an error; an empty section is returned.
  Section section(std::string_view key);
  /// A nested mapping that may be absent.
  std::optional<Section> optional_section(std::string_view key);
  /// A sequence of mappings (e.g. a list of compartments); empty and an error when `required` and absent.
  std::vector<Section> sequence(std::string_view key, bool required = true);

  [[nodiscard]] bool has(std::string_view key) const;
  [[nodiscard]] const std::string& path() const { return path_; }

  /// Records an issue at this section (or at `key` within it) — for checks across several keys.
  void fail(std::string_view key, const std::string& reason) const;

  /// Reports every key of this section, and of every section read from it, that was never read,
  /// and every key given twice in one mapping.
  void reject_unknown_keys();

 private:
  friend class Reader;
  Section(Reader* reader, YAML::Node node, std::string path);
  [[nodiscard]] std::string child_path(std::string_view key) const;
  YAML::Node lookup(std::string_view key);  // marks the key as read
  void record(const YAML::Node& at, const std::string& key_path, const std::string& reason) const;

  template <class T>
  bool convert(const YAML::Node& node, const std::string& key_path, const Range& range, T& out) const;

  Reader* reader_;
  YAML::Node node_;
  std::string path_;
  std::shared_ptr<std::vector<std::string>> read_keys_;
  std::shared_ptr<std::vector<Section>> children_;
};

/// Reads one Document and collects its issues.
class Reader {
 public:
  explicit Reader(const Document& document);
  Section& root() { return *root_; }
  [[nodiscard]] bool ok() const { return issues_.empty(); }
  [[nodiscard]] const std::vector<Issue>& issues() const { return issues_; }
  /// All issues as one message, one per line; empty when ok.
  [[nodiscard]] std::string message() const;
  /// Ok, or an Error carrying message().
  [[nodiscard]] Status status() const;

 private:
  friend class Section;
  std::string file_;
  std::vector<Issue> issues_;
  std::unique_ptr<Section> root_;
};

}  // namespace ballast::config
