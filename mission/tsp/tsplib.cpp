#include "mission/tsp/tsplib.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <optional>
#include <system_error>
#include <vector>

namespace ballast::mission::tsp {
namespace {

constexpr std::string_view kWhitespace = " \t\r\f\v";

std::string_view trim(std::string_view s) {
  const auto first = s.find_first_not_of(kWhitespace);
  if (first == std::string_view::npos) return {};
  const auto last = s.find_last_not_of(kWhitespace);
  return s.substr(first, last - first + 1);
}

std::vector<std::string_view> split_fields(std::string_view s) {
  std::vector<std::string_view> fields;
  std::size_t i = 0;
  while (i < s.size()) {
    const auto begin = s.find_first_not_of(kWhitespace, i);
    if (begin == std::string_view::npos) break;
    auto end = s.find_first_of(kWhitespace, begin);
    if (end == std::string_view::npos) end = s.size();
    fields.push_back(s.substr(begin, end - begin));
    i = end;
  }
  return fields;
}

/// Text quoted for a message, shortened so a binary blob does not flood the terminal.
std::string quoted(std::string_view s) {
  constexpr std::size_t kLongest = 40;
  std::string out = "'";
  for (const char ch : s.substr(0, kLongest)) out += (ch >= 0x20 && ch < 0x7f) ? ch : '?';
  if (s.size() > kLongest) out += "...";
  return out + "'";
}

std::optional<std::int64_t> parse_integer(std::string_view token) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  std::int64_t value = 0;
  const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
  if (ec != std::errc{} || end != token.data() + token.size() || token.empty()) return std::nullopt;
  return value;
}

std::optional<double> parse_real(std::string_view token) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  double value = 0.0;
  const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
  if (ec != std::errc{} || end != token.data() + token.size() || token.empty() || !std::isfinite(value)) {
    return std::nullopt;
  }
  return value;
}

// The line cursor: hands out non-blank lines with their 1-based numbers.
class Lines {
 public:
  explicit Lines(std::string_view text) : text_(text) {}
  /// Next non-blank line (trimmed), or nullopt at the end of the text.
  std::optional<std::string_view> next() {
    while (offset_ < text_.size()) {
      auto end = text_.find('\n', offset_);
      if (end == std::string_view::npos) end = text_.size();
      const std::string_view line = trim(text_.substr(offset_, end - offset_));
      offset_ = end + 1;
      ++number_;
      if (!line.empty()) return line;
    }
    return std::nullopt;
  }
  [[nodiscard]] std::size_t number() const { return number_; }

 private:
  std::string_view text_;
  std::size_t offset_ = 0;
  std::size_t number_ = 0;
};

Error at_line(std::size_t line, const std::string& reason) {
  return Error{"line " + std::to_string(line) + ": " + reason};
}

struct Header {
  std::optional<std::string> type, edge_weight_type, edge_weight_format;
  std::optional<std::size_t> dimension;
  bool has_name = false;
};

class Parser {
 public:
  explicit Parser(std::string_view text) : lines_(text) {}

  Result<TsplibInstance> run() {
    while (const auto line = lines_.next()) {
      if (*line == "EOF") break;
      const auto colon = line->find(':');
      const std::string key(trim(line->substr(0, colon)));
      const std::string_view value =
          colon == std::string_view::npos ? std::string_view{} : trim(line->substr(colon + 1));
      if (auto status = keyword(key, value); !status) return status.error();
    }
    return finish();
  }

 private:
  Status keyword(const std::string& key, std::string_view value) {
    const std::size_t ln = lines_.number();
    if (!key.empty() && (std::isdigit(static_cast<unsigned char>(key.front())) != 0 || key.front() == '-' ||
                         key.front() == '+' || key.front() == '.')) {
      return at_line(ln, "unexpected data " + quoted(key) +
                             " outside a data section (more entries than DIMENSION, or a missing section name?)");
    }
    if (key.empty() || key.find_first_of(kWhitespace) != std::string::npos) {
      return at_line(ln, "expected 'KEYWORD : value' or a section name, got " + quoted(key.empty() ? value : key));
    }
    if (key == "COMMENT") {
      if (!instance_.comment.empty()) instance_.comment += "; ";
      instance_.comment += std::string(value);
      return {};
    }
    if (key == "NODE_COORD_SECTION") return node_coord_section();
    if (key == "EDGE_WEIGHT_SECTION") return edge_weight_section();
    if (key == "NAME") {
      if (header_.has_name) return at_line(ln, "NAME given twice");
      header_.has_name = true;
      instance_.name = std::string(value);
      return {};
    }
    if (key == "TYPE") {
      if (header_.type) return at_line(ln, "TYPE given twice");
      if (value != "TSP" && value != "ATSP") {
        return at_line(ln, "unsupported TYPE " + quoted(value) + " (supported: TSP, ATSP)");
      }
      header_.type = std::string(value);
      instance_.type = value == "TSP" ? ProblemType::kSymmetric : ProblemType::kAsymmetric;
      return {};
    }
    if (key == "DIMENSION") {
      if (header_.dimension) return at_line(ln, "DIMENSION given twice");
      const auto n = parse_integer(value);
      if (!n || *n < 1 || static_cast<std::uint64_t>(*n) > kMaxTsplibDimension) {
        return at_line(
            ln, "DIMENSION must be an integer in 1.." + std::to_string(kMaxTsplibDimension) + ", got " + quoted(value));
      }
      header_.dimension = static_cast<std::size_t>(*n);
      return {};
    }
    if (key == "EDGE_WEIGHT_TYPE") {
      if (header_.edge_weight_type) return at_line(ln, "EDGE_WEIGHT_TYPE given twice");
      if (value != "EUC_2D" && value != "EXPLICIT") {
        return at_line(ln, "unsupported EDGE_WEIGHT_TYPE " + quoted(value) + " (supported: EUC_2D, EXPLICIT)");
      }
      header_.edge_weight_type = std::string(value);
      return {};
    }
    if (key == "EDGE_WEIGHT_FORMAT") {
      if (header_.edge_weight_format) return at_line(ln, "EDGE_WEIGHT_FORMAT given twice");
      if (value != "FULL_MATRIX") {
        return at_line(ln, "unsupported EDGE_WEIGHT_FORMAT " + quoted(value) + " (supported: FULL_MATRIX)");
      }
      header_.edge_weight_format = std::string(value);
      return {};
    }
    if (key == "NODE_COORD_TYPE") {
      if (value != "TWOD_COORDS") {
        return at_line(ln, "unsupported NODE_COORD_TYPE " + quoted(value) + " (supported: TWOD_COORDS)");
      }
      return {};
    }
    if (key == "DISPLAY_DATA_TYPE") return {};  // how to draw the instance; irrelevant to its costs
    return at_line(ln, "unknown keyword " + quoted(key));
  }

  /// The keywords a data section depends on must come before it (TSPLIB 95 §1: specification part,
  /// then data part).
  Status require_header(std::string_view section, std::string_view weight_type) {
    const std::size_t ln = lines_.number();
    const std::string name(section);
    if (data_seen_) return at_line(ln, name + " given twice, or both data sections given");
    if (!header_.type) return at_line(ln, name + " before TYPE");
    if (!header_.dimension) return at_line(ln, name + " before DIMENSION");
    if (!header_.edge_weight_type) return at_line(ln, name + " before EDGE_WEIGHT_TYPE");
    if (*header_.edge_weight_type != weight_type) {
      return at_line(ln, name + " does not go with EDGE_WEIGHT_TYPE " + *header_.edge_weight_type);
    }
    data_seen_ = true;
    return {};
  }

  Status node_coord_section() {
    if (auto status = require_header("NODE_COORD_SECTION", "EUC_2D"); !status) return status;
    if (*header_.type != "TSP") return at_line(lines_.number(), "EUC_2D coordinates are supported for TYPE TSP only");
    const std::size_t n = *header_.dimension;
    std::vector<double> x(n), y(n);
    std::vector<std::size_t> seen_on(n, 0);
    for (std::size_t k = 0; k < n; ++k) {
      const auto line = lines_.next();
      const std::size_t ln = lines_.number();
      if (!line || *line == "EOF") {
        return at_line(ln, "NODE_COORD_SECTION ends after " + std::to_string(k) + " of " + std::to_string(n) +
                               " nodes (DIMENSION)");
      }
      const auto fields = split_fields(*line);
      if (fields.size() != 3) {
        return at_line(ln, "NODE_COORD_SECTION: expected 'id x y', got " + std::to_string(fields.size()) +
                               " fields in " + quoted(*line));
      }
      const auto id = parse_integer(fields[0]);
      if (!id || *id < 1 || static_cast<std::uint64_t>(*id) > n) {
        return at_line(
            ln, "NODE_COORD_SECTION: node id " + quoted(fields[0]) + " is not an integer in 1.." + std::to_string(n));
      }
      const auto index = static_cast<std::size_t>(*id - 1);
      if (seen_on[index] != 0) {
        return at_line(ln, "NODE_COORD_SECTION: node " + std::to_string(*id) + " given twice (first on line " +
                               std::to_string(seen_on[index]) + ")");
      }
      seen_on[index] = ln;
      for (std::size_t axis = 0; axis < 2; ++axis) {
        const auto v = parse_real(fields[1 + axis]);
        if (!v || std::abs(*v) > kMaxTsplibCoordinate) {
          return at_line(ln, std::string("NODE_COORD_SECTION: node ") + std::to_string(*id) + " coordinate " +
                                 (axis == 0 ? "x" : "y") + " " + quoted(fields[1 + axis]) +
                                 " is not a finite number of magnitude <= 1e9");
        }
        (axis == 0 ? x : y)[index] = *v;
      }
    }
    instance_.costs = IntCostMatrix(n, 0);
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t j = 0; j < n; ++j) {
        if (i != j) instance_.costs(i, j) = euc_2d_distance(x[i], y[i], x[j], y[j]);
      }
    }
    return {};
  }

  Status edge_weight_section() {
    if (auto status = require_header("EDGE_WEIGHT_SECTION", "EXPLICIT"); !status) return status;
    if (!header_.edge_weight_format) {
      return at_line(lines_.number(), "EDGE_WEIGHT_SECTION before EDGE_WEIGHT_FORMAT");
    }
    if (*header_.type != "ATSP") {
      return at_line(lines_.number(), "EXPLICIT weights are supported for TYPE ATSP only");
    }
    const std::size_t n = *header_.dimension;
    const std::size_t wanted = n * n;
    instance_.costs = IntCostMatrix(n, 0);
    std::size_t have = 0;
    while (have < wanted) {
      const auto line = lines_.next();
      const std::size_t ln = lines_.number();
      if (!line || *line == "EOF") {
        return at_line(ln, "EDGE_WEIGHT_SECTION ends after " + std::to_string(have) + " of " + std::to_string(wanted) +
                               " weights (DIMENSION² for FULL_MATRIX)");
      }
      for (const std::string_view token : split_fields(*line)) {
        if (have == wanted) {
          return at_line(ln, "EDGE_WEIGHT_SECTION: more than " + std::to_string(wanted) +
                                 " weights (DIMENSION² for FULL_MATRIX); extra " + quoted(token));
        }
        const auto w = parse_integer(token);
        const std::size_t row = have / n;
        const std::size_t column = have % n;
        if (!w) {
          return at_line(ln, "EDGE_WEIGHT_SECTION: weight (row " + std::to_string(row + 1) + ", column " +
                                 std::to_string(column + 1) + ") " + quoted(token) + " is not an integer");
        }
        if (*w > kMaxTsplibWeight || *w < -kMaxTsplibWeight) {
          return at_line(ln, "EDGE_WEIGHT_SECTION: weight (row " + std::to_string(row + 1) + ", column " +
                                 std::to_string(column + 1) + ") " + quoted(token) + " is out of range ±1e12");
        }
        instance_.costs(row, column) = *w;
        ++have;
      }
    }
    return {};
  }

  Result<TsplibInstance> finish() {
    const std::size_t ln = std::max<std::size_t>(1, lines_.number());  // an empty file is "line 1"
    if (!header_.type) return at_line(ln, "end of file without TYPE");
    if (!header_.dimension) return at_line(ln, "end of file without DIMENSION");
    if (!header_.edge_weight_type) return at_line(ln, "end of file without EDGE_WEIGHT_TYPE");
    if (!data_seen_) {
      return at_line(ln, std::string("end of file without ") +
                             (*header_.edge_weight_type == "EUC_2D" ? "NODE_COORD_SECTION" : "EDGE_WEIGHT_SECTION"));
    }
    return std::move(instance_);
  }

  Lines lines_;
  Header header_;
  TsplibInstance instance_;
  bool data_seen_ = false;
};

}  // namespace

std::int64_t euc_2d_distance(double x1, double y1, double x2, double y2) {
  const double dx = x1 - x2;
  const double dy = y1 - y2;
  return static_cast<std::int64_t>(std::sqrt(dx * dx + dy * dy) + 0.5);
}

Result<TsplibInstance> parse_tsplib(std::string_view text) { return Parser(text).run(); }

}  // namespace ballast::mission::tsp
