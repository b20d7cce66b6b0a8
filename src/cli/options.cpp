#include "cli/options.hpp"

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <iostream>

namespace ballast::cli {

Options::Options(std::string program, std::string summary, std::string usage)
    : program_(std::move(program)), summary_(std::move(summary)), usage_(std::move(usage)) {
  flag("help", "show this help and exit");
}

Options& Options::flag(const std::string& name, const std::string& help) {
  specs_.push_back({name, "", help, std::nullopt, false});
  return *this;
}

Options& Options::value(const std::string& name, const std::string& metavar, const std::string& help,
                        std::optional<std::string> default_value) {
  specs_.push_back({name, metavar, help, std::move(default_value), true});
  return *this;
}

Options& Options::positional(const std::string& metavar, const std::string& help, bool optional) {
  positional_specs_.push_back({metavar, help, optional});
  return *this;
}

Options& Options::epilog(const std::string& text) {
  epilog_ = text;
  return *this;
}

const Options::Spec* Options::find(const std::string& name) const {
  for (const Spec& s : specs_) {
    if (s.name == name) return &s;
  }
  return nullptr;
}

std::string Options::help_text() const {
  std::string out = program_ + " — " + summary_ + "\n\nUsage: " + program_ + " " + usage_ + "\n";
  if (!positional_specs_.empty()) {
    out += "\nArguments:\n";
    for (const Positional& p : positional_specs_) {
      out += "  " + p.metavar + std::string(p.metavar.size() < 22 ? 22 - p.metavar.size() : 1, ' ') + p.help +
             (p.optional ? " (optional)" : "") + "\n";
    }
  }
  out += "\nOptions:\n";
  for (const Spec& s : specs_) {
    std::string left = "--" + s.name + (s.takes_value ? " " + s.metavar : "");
    out += "  " + left + std::string(left.size() < 22 ? 22 - left.size() : 1, ' ') + s.help;
    if (s.default_value && !s.default_value->empty()) out += " (default: " + *s.default_value + ")";
    out += "\n";
  }
  if (!epilog_.empty()) out += "\n" + epilog_ + (epilog_.back() == '\n' ? "" : "\n");
  return out;
}

void Options::error(const std::string& message) const {
  std::cerr << program_ << ": " << message << " (try --help)" << std::endl;
}

Options::Outcome Options::parse(int argc, const char* const* argv) {
  values_.clear();
  positionals_.clear();
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--") {
      for (++i; i < argc; ++i) positionals_.emplace_back(argv[i]);
      break;
    }
    if (arg.rfind("--", 0) == 0) {
      std::string name = arg.substr(2);
      std::optional<std::string> inline_value;
      if (const auto eq = name.find('='); eq != std::string::npos) {
        inline_value = name.substr(eq + 1);
        name = name.substr(0, eq);
      }
      const Spec* spec = find(name);
      if (spec == nullptr) {
        error("unknown option '--" + name + "'");
        return Outcome::kExitError;
      }
      if (name == "help") {
        std::cout << help_text();
        return Outcome::kExitOk;
      }
      if (spec->takes_value) {
        if (!inline_value) {
          if (i + 1 >= argc) {
            error("option '--" + name + "' needs a value (" + spec->metavar + ")");
            return Outcome::kExitError;
          }
          inline_value = argv[++i];
        }
        values_.emplace_back(name, *inline_value);
      } else {
        if (inline_value) {
          error("option '--" + name + "' takes no value");
          return Outcome::kExitError;
        }
        values_.emplace_back(name, "");
      }
    } else if (arg.size() > 1 && arg[0] == '-' && arg != "-") {
      if (arg == "-h") {
        std::cout << help_text();
        return Outcome::kExitOk;
      }
      error("unknown option '" + arg + "'");
      return Outcome::kExitError;
    } else {
      positionals_.push_back(arg);
    }
  }
  std::size_t required = 0;
  for (const Positional& p : positional_specs_) required += p.optional ? 0 : 1;
  if (positionals_.size() < required) {
    error("missing argument " + positional_specs_[positionals_.size()].metavar);
    return Outcome::kExitError;
  }
  if (positionals_.size() > positional_specs_.size()) {
    error("unexpected argument '" + positionals_[positional_specs_.size()] + "'");
    return Outcome::kExitError;
  }
  return Outcome::kRun;
}

bool Options::has(const std::string& name) const {
  for (const auto& [n, v] : values_) {
    if (n == name) return true;
  }
  return false;
}

std::string Options::get(const std::string& name) const {
  std::string result;
  bool found = false;
  for (const auto& [n, v] : values_) {
    if (n == name) {
      result = v;  // the last occurrence wins
      found = true;
    }
  }
  if (found) return result;
  const Spec* spec = find(name);
  return (spec != nullptr && spec->default_value) ? *spec->default_value : std::string();
}

std::optional<double> Options::get_double(const std::string& name) const {
  const std::string text = get(name);
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end == nullptr || *end != '\0' || errno != 0) {
    error("option '--" + name + "' expects a number, got '" + text + "'");
    return std::nullopt;
  }
  return v;
}

std::optional<long long> Options::get_int(const std::string& name) const {
  const std::string text = get(name);
  char* end = nullptr;
  errno = 0;
  const long long v = std::strtoll(text.c_str(), &end, 10);
  if (text.empty() || end == nullptr || *end != '\0' || errno != 0) {
    error("option '--" + name + "' expects an integer, got '" + text + "'");
    return std::nullopt;
  }
  return v;
}

}  // namespace ballast::cli
