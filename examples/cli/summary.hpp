#pragma once
// The summary a subcommand prints: ordered `name value...` lines on stdout, or one JSON object with --json.

#include "rlfd/io/csv.hpp"

#include <ostream>
#include <string>
#include <utility>
#include <vector>

namespace rlfd_cli {

class Summary {
 public:
  void add(const std::string& name, double value) {
    entries_.push_back({name, {rlfd::format_number(value)}, false, false});
  }
  void add(const std::string& name, long value) { entries_.push_back({name, {std::to_string(value)}, false, false}); }
  void add(const std::string& name, int value) { add(name, static_cast<long>(value)); }
  void add(const std::string& name, const std::string& value) { entries_.push_back({name, {value}, true, false}); }
  void add(const std::string& name, const char* value) { add(name, std::string(value)); }
  /// A list of numbers: `name v1 v2 ...` in text, an array in JSON.
  void add_list(const std::string& name, const std::vector<double>& values) {
    Entry e{name, {}, false, true};
    for (double v : values) e.values.push_back(rlfd::format_number(v));
    entries_.push_back(std::move(e));
  }

  void print(std::ostream& out, bool json) const {
    if (!json) {
      for (const auto& e : entries_) {
        out << e.name;
        for (const auto& v : e.values) out << ' ' << v;
        out << '\n';
      }
      return;
    }
    out << '{';
    for (std::size_t i = 0; i < entries_.size(); ++i) {
      const auto& e = entries_[i];
      out << (i ? "," : "") << '"' << escape(e.name) << "\":";
      if (e.is_list) {
        out << '[';
        for (std::size_t k = 0; k < e.values.size(); ++k) out << (k ? "," : "") << e.values[k];
        out << ']';
      } else if (e.is_text) {
        out << '"' << escape(e.values.front()) << '"';
      } else {
        out << e.values.front();
      }
    }
    out << "}\n";
  }

 private:
  struct Entry {
    std::string name;
    std::vector<std::string> values;
    bool is_text;
    bool is_list;
  };
  static std::string escape(const std::string& s) {
    std::string out;
    for (char c : s) {
      if (c == '"' || c == '\\') {
        out += '\\';
        out += c;
      } else if (static_cast<unsigned char>(c) < 32) {
        out += ' ';
      } else {
        out += c;
      }
    }
    return out;
  }
  std::vector<Entry> entries_;
};

}  // namespace rlfd_cli
