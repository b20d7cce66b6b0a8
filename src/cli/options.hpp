#pragma once
// Command-line options for every Ballast program: `--help` prints the usage and exits 0; a bad
// option prints one line naming it and exits 2. Options take the forms `--name VALUE`,
// `--name=VALUE` and `--flag`; the rest are positional arguments.
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace ballast::cli {

class Options {
 public:
  /// `program` is the name in messages, `summary` the first line of --help, `usage` e.g. "[options] FILE".
  Options(std::string program, std::string summary, std::string usage = "[options]");

  /// A flag without a value.
  Options& flag(const std::string& name, const std::string& help);
  /// An option with a value; `metavar` names the value in --help, `default_value` is shown there.
  Options& value(const std::string& name, const std::string& metavar, const std::string& help,
                 std::optional<std::string> default_value = std::nullopt);
  /// A positional argument (required unless `optional`).
  Options& positional(const std::string& metavar, const std::string& help, bool optional = false);
  /// Text appended to --help (examples, notes).
  Options& epilog(const std::string& text);

  enum class Outcome { kRun, kExitOk, kExitError };
  /// Parses argv; prints help or the one-line error itself. Run the program only on kRun.
  Outcome parse(int argc, const char* const* argv);

  [[nodiscard]] bool has(const std::string& name) const;
  [[nodiscard]] std::string get(const std::string& name) const;  ///< value or its default ("" if none)
  /// Numeric value; on a malformed number prints one line and returns nullopt.
  [[nodiscard]] std::optional<double> get_double(const std::string& name) const;
  [[nodiscard]] std::optional<long long> get_int(const std::string& name) const;
  [[nodiscard]] const std::vector<std::string>& positionals() const { return positionals_; }
  [[nodiscard]] std::string help_text() const;
  [[nodiscard]] const std::string& program() const { return program_; }

  /// Prints "program: message" to stderr (one line) — for errors found after parsing.
  void error(const std::string& message) const;

 private:
  struct Spec {
    std::string name, metavar, help;
    std::optional<std::string> default_value;
    bool takes_value = false;
  };
  struct Positional {
    std::string metavar, help;
    bool optional = false;
  };
  const Spec* find(const std::string& name) const;

  std::string program_, summary_, usage_, epilog_;
  std::vector<Spec> specs_;
  std::vector<Positional> positional_specs_;
  std::vector<std::pair<std::string, std::string>> values_;
  std::vector<std::string> positionals_;
};

}  // namespace ballast::cli
