#include "config/config.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

namespace ballast::config {
namespace {

std::string format_number(double v) {
  std::ostringstream out;
  out << v;
  return out.str();
}

std::string describe(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Null:
      return "null";
    case YAML::NodeType::Scalar:
      return "'" + node.Scalar() + "'";
    case YAML::NodeType::Sequence:
      return "a sequence";
    case YAML::NodeType::Map:
      return "a mapping";
    case YAML::NodeType::Undefined:
      break;
  }
  return "nothing";
}

std::string range_text(const Range& range) {
  return "[" + format_number(range.min) + ", " + format_number(range.max) + "]";
}

bool in_range(double v, const Range& range) { return v >= range.min && v <= range.max; }

}  // namespace

std::string Issue::message() const {
  std::string out = file;
  if (line > 0) out += ":" + std::to_string(line) + ":" + std::to_string(column);
  out += ": ";
  if (!key_path.empty()) out += key_path + ": ";
  out += reason;
  return out;
}

Result<Document> Document::load(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{path + ": cannot open configuration file (missing or unreadable)"};
  std::stringstream text;
  text << in.rdbuf();
  return parse(text.str(), path);
}

Result<Document> Document::parse(const std::string& text, const std::string& name) {
  try {
    YAML::Node root = YAML::Load(text);
    if (!root.IsDefined() || root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
    if (!root.IsMap()) return Error{name + ": the top level must be a mapping of keys, got " + describe(root)};
    return Document(name, root);
  } catch (const YAML::Exception& e) {
    return Error{name + ":" + std::to_string(e.mark.line + 1) + ":" + std::to_string(e.mark.column + 1) +
                 ": YAML syntax error: " + e.msg};
  }
}

// ---- Reader ------------------------------------------------------------------------------------

Reader::Reader(const Document& document) : file_(document.name()) {
  root_.reset(new Section(this, document.root(), ""));
}

std::string Reader::message() const {
  std::string out;
  for (const Issue& issue : issues_) {
    if (!out.empty()) out += '\n';
    out += issue.message();
  }
  return out;
}

Status Reader::status() const {
  if (ok()) return {};
  return Error{message()};
}

// ---- Section -----------------------------------------------------------------------------------

Section::Section(Reader* reader, YAML::Node node, std::string path)
    : reader_(reader),
      node_(std::move(node)),
      path_(std::move(path)),
      read_keys_(std::make_shared<std::vector<std::string>>()),
      children_(std::make_shared<std::vector<Section>>()) {}

std::string Section::child_path(std::string_view key) const {
  if (path_.empty()) return std::string(key);
  return path_ + "." + std::string(key);
}

bool Section::has(std::string_view key) const { return node_.IsMap() && node_[std::string(key)].IsDefined(); }

YAML::Node Section::lookup(std::string_view key) {
  read_keys_->emplace_back(key);
  if (!node_.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
  const YAML::Node& const_node = node_;  // const operator[] never inserts
  return const_node[std::string(key)];
}

void Section::record(const YAML::Node& at, const std::string& key_path, const std::string& reason) const {
  Issue issue{reader_->file_, key_path, 0, 0, reason};
  const YAML::Mark mark = at.IsDefined() ? at.Mark() : node_.Mark();
  if (mark.line >= 0) {
    issue.line = mark.line + 1;
    issue.column = mark.column + 1;
  }
  reader_->issues_.push_back(std::move(issue));
}

void Section::fail(std::string_view key, const std::string& reason) const {
  const std::string key_path = key.empty() ? path_ : child_path(key);
  const YAML::Node at =
      (!key.empty() && node_.IsMap()) ? static_cast<const YAML::Node&>(node_)[std::string(key)] : node_;
  record(at, key_path, reason);
}

template <>
bool Section::convert<double>(const YAML::Node& node, const std::string& key_path, const Range& range,
                              double& out) const {
  if (!node.IsScalar()) {
    record(node, key_path, "expected a number, got " + describe(node));
    return false;
  }
  double v = 0;
  if (!YAML::convert<double>::decode(node, v)) {
    record(node, key_path, "expected a number, got " + describe(node));
    return false;
  }
  if (!std::isfinite(v)) {
    record(node, key_path, "must be a finite number (got " + node.Scalar() + ")");
    return false;
  }
  if (!in_range(v, range)) {
    record(node, key_path, "must be in " + range_text(range) + " (got " + node.Scalar() + ")");
    return false;
  }
  out = v;
  return true;
}

template <>
bool Section::convert<std::int64_t>(const YAML::Node& node, const std::string& key_path, const Range& range,
                                    std::int64_t& out) const {
  std::int64_t v = 0;
  if (!node.IsScalar() || !YAML::convert<std::int64_t>::decode(node, v)) {
    record(node, key_path, "expected an integer, got " + describe(node));
    return false;
  }
  if (!in_range(static_cast<double>(v), range)) {
    record(node, key_path, "must be in " + range_text(range) + " (got " + node.Scalar() + ")");
    return false;
  }
  out = v;
  return true;
}

template <>
bool Section::convert<int>(const YAML::Node& node, const std::string& key_path, const Range& range, int& out) const {
  std::int64_t wide = 0;
  Range clipped{std::max(range.min, -2147483648.0), std::min(range.max, 2147483647.0)};
  if (!convert<std::int64_t>(node, key_path, clipped, wide)) return false;
  out = static_cast<int>(wide);
  return true;
}

template <>
bool Section::convert<bool>(const YAML::Node& node, const std::string& key_path, const Range& /*range*/,
                            bool& out) const {
  bool v = false;
  if (!node.IsScalar() || !YAML::convert<bool>::decode(node, v)) {
    record(node, key_path, "expected true or false, got " + describe(node));
    return false;
  }
  out = v;
  return true;
}

template <>
bool Section::convert<std::string>(const YAML::Node& node, const std::string& key_path, const Range& /*range*/,
                                   std::string& out) const {
  if (!node.IsScalar()) {
    record(node, key_path, "expected a string, got " + describe(node));
    return false;
  }
  out = node.Scalar();
  return true;
}

template <>
bool Section::convert<std::vector<double>>(const YAML::Node& node, const std::string& key_path, const Range& range,
                                           std::vector<double>& out) const {
  if (!node.IsSequence()) {
    record(node, key_path, "expected a sequence of numbers, got " + describe(node));
    return false;
  }
  std::vector<double> values;
  bool ok = true;
  for (std::size_t i = 0; i < node.size(); ++i) {
    double v = 0;
    ok = convert<double>(node[i], key_path + "[" + std::to_string(i) + "]", range, v) && ok;
    values.push_back(v);
  }
  if (ok) out = std::move(values);
  return ok;
}

template <>
bool Section::convert<std::vector<std::string>>(const YAML::Node& node, const std::string& key_path, const Range& range,
                                                std::vector<std::string>& out) const {
  if (!node.IsSequence()) {
    record(node, key_path, "expected a sequence of strings, got " + describe(node));
    return false;
  }
  std::vector<std::string> values;
  bool ok = true;
  for (std::size_t i = 0; i < node.size(); ++i) {
    std::string v;
    ok = convert<std::string>(node[i], key_path + "[" + std::to_string(i) + "]", range, v) && ok;
    values.push_back(std::move(v));
  }
  if (ok) out = std::move(values);
  return ok;
}

template <class T>
T Section::required(std::string_view key, const Range& range) {
  const YAML::Node node = lookup(key);
  T out{};
  if (!node.IsDefined()) {
    record(node_, child_path(key), "missing required key");
    return out;
  }
  convert<T>(node, child_path(key), range, out);
  return out;
}

template <class T>
T Section::optional(std::string_view key, T default_value, const Range& range) {
  const YAML::Node node = lookup(key);
  if (!node.IsDefined()) return default_value;
  T out = default_value;
  if (!convert<T>(node, child_path(key), range, out)) return default_value;
  return out;
}

template double Section::required<double>(std::string_view, const Range&);
template std::int64_t Section::required<std::int64_t>(std::string_view, const Range&);
template int Section::required<int>(std::string_view, const Range&);
template bool Section::required<bool>(std::string_view, const Range&);
template std::string Section::required<std::string>(std::string_view, const Range&);
template std::vector<double> Section::required<std::vector<double>>(std::string_view, const Range&);
template std::vector<std::string> Section::required<std::vector<std::string>>(std::string_view, const Range&);
template double Section::optional<double>(std::string_view, double, const Range&);
template std::int64_t Section::optional<std::int64_t>(std::string_view, std::int64_t, const Range&);
template int Section::optional<int>(std::string_view, int, const Range&);
template bool Section::optional<bool>(std::string_view, bool, const Range&);
template std::string Section::optional<std::string>(std::string_view, std::string, const Range&);
template std::vector<double> Section::optional<std::vector<double>>(std::string_view, std::vector<double>,
                                                                    const Range&);
template std::vector<std::string> Section::optional<std::vector<std::string>>(std::string_view,
                                                                              std::vector<std::string>, const Range&);

namespace {
std::string choices_text(const std::vector<std::string>& choices) {
  std::string out;
  for (const auto& c : choices) out += (out.empty() ? "" : ", ") + c;
  return out;
}
}  // namespace

std::string Section::required_choice(std::string_view key, const std::vector<std::string>& choices) {
  const bool present = has(key);
  std::string value = required<std::string>(key);
  if (present && !value.empty() && std::find(choices.begin(), choices.end(), value) == choices.end()) {
    fail(key, "must be one of " + choices_text(choices) + " (got '" + value + "')");
  }
  return value;
}

std::string Section::optional_choice(std::string_view key, std::string default_value,
                                     const std::vector<std::string>& choices) {
  std::string value = optional<std::string>(key, default_value);
  if (std::find(choices.begin(), choices.end(), value) == choices.end()) {
    fail(key, "must be one of " + choices_text(choices) + " (got '" + value + "')");
    return default_value;
  }
  return value;
}

Eigen::Vector3d Section::required_vec3(std::string_view key, const Range& range) {
  const YAML::Node node = lookup(key);
  if (node.IsDefined() && node.IsSequence() && node.size() != 3) {
    fail(key, "expected 3 numbers [x, y, z], got " + std::to_string(node.size()));
    return Eigen::Vector3d::Zero();
  }
  const std::vector<double> v = required<std::vector<double>>(key, range);
  if (v.size() != 3) return Eigen::Vector3d::Zero();  // the issue is already recorded
  return {v[0], v[1], v[2]};
}

Eigen::Vector3d Section::optional_vec3(std::string_view key, const Eigen::Vector3d& default_value, const Range& range) {
  if (!has(key)) {
    lookup(key);
    return default_value;
  }
  return required_vec3(key, range);
}

Section Section::section(std::string_view key) {
  for (const Section& existing : *children_) {  // reading a section again shares its read keys
    if (existing.path_ == child_path(key)) return existing;
  }
  const YAML::Node node = lookup(key);
  if (!node.IsDefined()) {
    record(node_, child_path(key), "missing required section");
  } else if (!node.IsMap()) {
    record(node, child_path(key), "expected a mapping of keys, got " + describe(node));
  }
  // An undefined (zombie) node throws on IsMap(): test IsDefined() first.
  Section child(reader_, node.IsDefined() && node.IsMap() ? node : YAML::Node(YAML::NodeType::Map), child_path(key));
  children_->push_back(child);
  return child;
}

std::optional<Section> Section::optional_section(std::string_view key) {
  if (!has(key)) {
    lookup(key);
    return std::nullopt;
  }
  return section(key);
}

std::vector<Section> Section::sequence(std::string_view key, bool is_required) {
  const YAML::Node node = lookup(key);
  std::vector<Section> items;
  if (!node.IsDefined()) {
    if (is_required) record(node_, child_path(key), "missing required list");
    return items;
  }
  if (!node.IsSequence()) {
    record(node, child_path(key), "expected a list, got " + describe(node));
    return items;
  }
  for (std::size_t i = 0; i < node.size(); ++i) {
    const std::string item_path = child_path(key) + "[" + std::to_string(i) + "]";
    if (!node[i].IsMap()) {
      record(node[i], item_path, "expected a mapping of keys, got " + describe(node[i]));
      continue;
    }
    Section item(reader_, node[i], item_path);
    children_->push_back(item);
    items.push_back(item);
  }
  return items;
}

void Section::reject_unknown_keys() {
  if (node_.IsMap()) {
    std::vector<std::string> seen;
    for (const auto& entry : node_) {
      const std::string key = entry.first.Scalar();
      // yaml-cpp keeps the first of two equal keys silently; a repeated key is a typo to report.
      if (std::find(seen.begin(), seen.end(), key) != seen.end()) {
        record(entry.first, child_path(key), "duplicate key (only the first one would be used)");
        continue;
      }
      seen.push_back(key);
      if (std::find(read_keys_->begin(), read_keys_->end(), key) == read_keys_->end()) {
        record(entry.first, child_path(key), "unknown key (check its spelling and docs)");
      }
    }
  }
  std::vector<std::string> done;  // a section read twice is checked once
  for (Section& child : *children_) {
    if (std::find(done.begin(), done.end(), child.path_) != done.end()) continue;
    done.push_back(child.path_);
    child.reject_unknown_keys();
  }
}

}  // namespace ballast::config
