#pragma once
// Command-line arguments of one `rlfd` subcommand: positionals, `--name value`, `--name=value`, flags.
// Unknown options, missing values and malformed numbers are errors that name the option.

#include <cstdlib>
#include <map>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace rlfd_cli {

/// A usage error: printed with a pointer to --help, exit code 2.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class Args {
 public:
  /// `value_options` take a value; `flag_options` do not. Names are given without the leading "--".
  Args(const std::string& command, const std::vector<std::string>& tokens, const std::set<std::string>& value_options,
       const std::set<std::string>& flag_options)
      : command_(command) {
    bool only_positionals = false;
    for (std::size_t i = 0; i < tokens.size(); ++i) {
      const std::string& token = tokens[i];
      const bool looks_numeric = token.size() > 1 && token[0] == '-' &&
                                 (std::isdigit(static_cast<unsigned char>(token[1])) || token[1] == '.');
      if (only_positionals || token.size() < 2 || token[0] != '-' || looks_numeric) {
        positionals_.push_back(token);
        continue;
      }
      if (token == "--") {
        only_positionals = true;
        continue;
      }
      if (token.rfind("--", 0) != 0) throw UsageError("unknown option '" + token + "' for 'rlfd " + command + "'");
      std::string name = token.substr(2);
      std::string value;
      bool has_value = false;
      const auto eq = name.find('=');
      if (eq != std::string::npos) {
        value = name.substr(eq + 1);
        name = name.substr(0, eq);
        has_value = true;
      }
      if (flag_options.count(name)) {
        if (has_value) throw UsageError("option --" + name + " of 'rlfd " + command + "' takes no value");
        flags_.insert(name);
      } else if (value_options.count(name)) {
        if (!has_value) {
          if (i + 1 >= tokens.size()) throw UsageError("option --" + name + " of 'rlfd " + command + "' needs a value");
          value = tokens[++i];
        }
        if (values_.count(name)) throw UsageError("option --" + name + " given twice");
        values_[name] = value;
      } else {
        throw UsageError("unknown option '--" + name + "' for 'rlfd " + command + "'");
      }
    }
  }

  bool flag(const std::string& name) const { return flags_.count(name) != 0; }
  bool has(const std::string& name) const { return values_.count(name) != 0; }
  const std::vector<std::string>& positionals() const { return positionals_; }

  std::string value(const std::string& name, const std::string& fallback = "") const {
    const auto it = values_.find(name);
    return it == values_.end() ? fallback : it->second;
  }
  std::string required(const std::string& name) const {
    if (!has(name)) throw UsageError("'rlfd " + command_ + "' needs --" + name);
    return value(name);
  }
  double number(const std::string& name, double fallback) const {
    return has(name) ? parse_number(value(name), "--" + name) : fallback;
  }
  long integer(const std::string& name, long fallback) const {
    return has(name) ? parse_integer(value(name), "--" + name) : fallback;
  }

  /// The value of --name as exactly `fields.size()` comma-separated finite numbers (`fields` names them
  /// for the message), or `fallback` when the option is absent.
  std::vector<double> numbers(const std::string& name, const std::vector<std::string>& fields,
                              const std::vector<double>& fallback) const {
    return has(name) ? parse_numbers(value(name), fields, "--" + name) : fallback;
  }

  /// "a,b,c" as numbers, exactly one per name in `fields`; `what` names the source in messages.
  static std::vector<double> parse_numbers(const std::string& text, const std::vector<std::string>& fields,
                                           const std::string& what) {
    std::vector<std::string> items(1);
    for (char c : text) {
      if (c == ',') {
        items.emplace_back();
      } else {
        items.back() += c;
      }
    }
    std::string expected;
    for (const auto& f : fields) expected += (expected.empty() ? "" : ",") + f;
    if (items.size() != fields.size()) {
      throw UsageError(what + ": expected " + std::to_string(fields.size()) + " comma-separated numbers " + expected +
                       ", got " + std::to_string(text.empty() ? 0 : items.size()) + " in '" + text + "'");
    }
    std::vector<double> out;
    for (std::size_t i = 0; i < items.size(); ++i) out.push_back(parse_number(items[i], what + " " + fields[i]));
    return out;
  }

  static double parse_number(const std::string& text, const std::string& what) {
    char* end = nullptr;
    const double v = std::strtod(text.c_str(), &end);
    if (text.empty() || end != text.c_str() + text.size() || !(v - v == 0.0)) {
      throw UsageError(what + ": expected a finite number, got '" + text + "'");
    }
    return v;
  }
  static long parse_integer(const std::string& text, const std::string& what) {
    char* end = nullptr;
    const long v = std::strtol(text.c_str(), &end, 10);
    if (text.empty() || end != text.c_str() + text.size()) {
      throw UsageError(what + ": expected a whole number, got '" + text + "'");
    }
    return v;
  }

 private:
  std::string command_;
  std::vector<std::string> positionals_;
  std::map<std::string, std::string> values_;
  std::set<std::string> flags_;
};

}  // namespace rlfd_cli
