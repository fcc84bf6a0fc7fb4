#pragma once
// Writing the experiment's files: numeric tables through the library's CSV writer (io/csv.hpp), and
// the two large tables with text columns (trials.csv, cycles.csv) through a small row builder that
// formats numbers with std::to_chars (no locale).

#include "rlfd/io/csv.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

namespace pick_and_pour {

/// One CSV row built field by field.
class CsvRow {
 public:
  /// A number in the shortest text that reads back to the same double ("inf", "-inf", "nan" when not finite).
  CsvRow& num(double v) {
    sep();
    if (!std::isfinite(v)) {
      text_ += std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf");
    } else {
      char buffer[32];
      const auto r = std::to_chars(buffer, buffer + sizeof(buffer), v);
      text_.append(buffer, r.ptr);
    }
    return *this;
  }
  /// A number with `digits` significant digits (general format), for the per-cycle table.
  CsvRow& num(double v, int digits) {
    sep();
    if (!std::isfinite(v)) {
      text_ += std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf");
    } else {
      char buffer[32];
      const auto r = std::to_chars(buffer, buffer + sizeof(buffer), v, std::chars_format::general, digits);
      text_.append(buffer, r.ptr);
    }
    return *this;
  }
  CsvRow& integer(long v) {
    sep();
    text_ += std::to_string(v);
    return *this;
  }
  CsvRow& flag(bool b) { return integer(b ? 1 : 0); }
  CsvRow& str(const std::string& s) {
    sep();
    text_ += s;
    return *this;
  }
  /// An empty field (an absent value).
  CsvRow& empty() {
    sep();
    return *this;
  }
  /// The row with its line end; the row is cleared.
  std::string take() {
    std::string out = std::move(text_);
    out += '\n';
    text_.clear();
    first_ = true;
    return out;
  }
  void clear() {
    text_.clear();
    first_ = true;
  }
  /// Appends the row and its line end to `out`, then clears it.
  void append_to(std::string& out) {
    out += text_;
    out += '\n';
    clear();
  }

 private:
  void sep() {
    if (!first_) text_ += ',';
    first_ = false;
  }
  std::string text_;
  bool first_ = true;
};

/// The header line of a table.
inline std::string csv_header(const std::vector<std::string>& columns) {
  std::string s;
  for (std::size_t i = 0; i < columns.size(); ++i) {
    if (i) s += ',';
    s += columns[i];
  }
  s += '\n';
  return s;
}

/// A file written piece by piece; throws std::runtime_error naming the file when it cannot be written.
class TextFile {
 public:
  explicit TextFile(const std::string& path) : path_(path), out_(path, std::ios::binary) {
    if (!out_) throw std::runtime_error(path + ": cannot open for writing");
  }
  void write(const std::string& text) {
    out_.write(text.data(), static_cast<std::streamsize>(text.size()));
    if (!out_) throw std::runtime_error(path_ + ": write failed");
  }
  void close() {
    out_.close();
    if (!out_) throw std::runtime_error(path_ + ": write failed");
  }

 private:
  std::string path_;
  std::ofstream out_;
};

}  // namespace pick_and_pour
