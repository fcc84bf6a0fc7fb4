#pragma once
/// \file
/// Numeric CSV files: a header row of column names, then rows of numbers.
///
/// - `#` starts a comment line (after optional blanks); blank lines are skipped; `\r\n` is accepted.
/// - Fields are separated by commas; blanks around a field are ignored; an empty field is an error.
/// - Numbers are parsed and printed with std::from_chars / std::to_chars: no locale is consulted, and
///   printing gives the shortest text that reads back to the same double (exact round trips).
/// - NaN and infinities are refused unless `CsvReadOptions::allow_non_finite` is set.
/// Every error is a std::runtime_error whose message starts with `file:line:column:` and says what was
/// expected. Writing goes to a temporary file that is renamed over the target, so a failed write never
/// leaves a half-written file behind.

#include <Eigen/Core>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

namespace rlfd {

/// A CSV table: named columns and a rows × columns matrix of values.
struct CsvTable {
  std::string source;                ///< file name (or the name given to parse_csv), for messages
  std::vector<std::string> columns;  ///< header names, in file order
  Eigen::MatrixXd values;            ///< one row per data row of the file
  std::vector<int> line_numbers;     ///< the file line (1-based) of each data row

  /// Index of the column called `name`; throws std::invalid_argument naming the file and the columns.
  inline Eigen::Index column(std::string_view name) const;
};

struct CsvReadOptions {
  bool allow_non_finite = false;  ///< accept nan / inf / -inf fields
  int min_rows = 1;               ///< fewer data rows than this is an error
};

/// Parses CSV text; `source` names it in error messages.
inline CsvTable parse_csv(std::string_view text, const std::string& source, const CsvReadOptions& options = {});

/// Reads and parses a CSV file.
inline CsvTable read_csv(const std::string& path, const CsvReadOptions& options = {});

/// Formats one double as the shortest text that reads back exactly.
inline std::string format_number(double value);

/// CSV text for a header and a matrix (rows = records).
inline std::string format_csv(const std::vector<std::string>& columns, const Eigen::Ref<const Eigen::MatrixXd>& values);

/// Writes CSV text to `path` atomically (temporary file + rename); throws std::runtime_error on failure.
inline void write_csv(const std::string& path, const std::vector<std::string>& columns,
                      const Eigen::Ref<const Eigen::MatrixXd>& values);

/// Writes any text to `path` atomically (temporary file + rename); throws std::runtime_error on failure.
inline void write_file_atomically(const std::string& path, std::string_view text);

// ------------------------------------------------------------------------------------------ details

namespace detail {

inline std::string csv_location(const std::string& source, int line, int column) {
  std::ostringstream os;
  os << source << ':' << line << ':' << column << ": ";
  return os.str();
}

inline std::string_view trim_blanks(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

/// One field with the 1-based column (character position) where it starts.
struct CsvField {
  std::string_view text;
  int column;
};

inline void split_csv_line(std::string_view line, std::vector<CsvField>& fields) {
  fields.clear();
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = line.find(',', start);
    const std::size_t end = comma == std::string_view::npos ? line.size() : comma;
    std::string_view raw = line.substr(start, end - start);
    std::size_t lead = 0;
    while (lead < raw.size() && (raw[lead] == ' ' || raw[lead] == '\t')) ++lead;
    fields.push_back({trim_blanks(raw), static_cast<int>(start + lead + 1)});
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
}

inline std::string quoted(std::string_view s) {
  std::string out = "'";
  for (char c : s.substr(0, 40)) out += (static_cast<unsigned char>(c) < 32) ? '?' : c;
  if (s.size() > 40) out += "...";
  out += "'";
  return out;
}

}  // namespace detail

inline Eigen::Index CsvTable::column(std::string_view name) const {
  for (std::size_t i = 0; i < columns.size(); ++i) {
    if (columns[i] == name) return static_cast<Eigen::Index>(i);
  }
  std::string list;
  for (const auto& c : columns) list += (list.empty() ? "" : ",") + c;
  throw std::invalid_argument(source + ": no column named '" + std::string(name) + "' (columns: " + list + ")");
}

inline CsvTable parse_csv(std::string_view text, const std::string& source, const CsvReadOptions& options) {
  CsvTable table;
  table.source = source;
  std::vector<double> flat;
  std::vector<detail::CsvField> fields;
  bool have_header = false;
  int line_number = 0;
  std::size_t pos = 0;
  while (pos < text.size()) {
    std::size_t eol = text.find('\n', pos);
    if (eol == std::string_view::npos) eol = text.size();
    std::string_view line = text.substr(pos, eol - pos);
    pos = eol + 1;
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line.find('\0') != std::string_view::npos) {
      throw std::runtime_error(detail::csv_location(source, line_number, 1) + "a NUL byte: this is not a text file");
    }
    const std::string_view content = detail::trim_blanks(line);
    if (content.empty() || content.front() == '#') continue;
    detail::split_csv_line(line, fields);
    if (!have_header) {
      for (const auto& f : fields) {
        if (f.text.empty()) {
          throw std::runtime_error(detail::csv_location(source, line_number, f.column) +
                                   "expected a column name in the header row, got an empty field");
        }
        for (const auto& existing : table.columns) {
          if (existing == f.text) {
            throw std::runtime_error(detail::csv_location(source, line_number, f.column) + "column name " +
                                     detail::quoted(f.text) + " appears twice in the header row");
          }
        }
        table.columns.emplace_back(f.text);
      }
      have_header = true;
      // At most one data row per remaining line: one allocation for the values and their line numbers.
      const std::string_view rest = text.substr(std::min(pos, text.size()));
      const auto lines = static_cast<std::size_t>(std::count(rest.begin(), rest.end(), '\n')) + 1;
      flat.reserve(lines * table.columns.size());
      table.line_numbers.reserve(lines);
      continue;
    }
    if (fields.size() != table.columns.size()) {
      std::ostringstream os;
      os << detail::csv_location(source, line_number, 1) << "expected " << table.columns.size()
         << " columns as in the header, got " << fields.size();
      throw std::runtime_error(os.str());
    }
    for (std::size_t c = 0; c < fields.size(); ++c) {
      const auto& f = fields[c];
      if (f.text.empty()) {
        throw std::runtime_error(detail::csv_location(source, line_number, f.column) + "expected a number in column '" +
                                 table.columns[c] + "', got an empty field");
      }
      double value = 0.0;
      const char* first = f.text.data();
      const char* last = first + f.text.size();
      if (*first == '+') ++first;  // from_chars refuses a leading '+', which CSV writers do emit
      const auto result = std::from_chars(first, last, value);
      if (result.ec == std::errc::result_out_of_range) {
        throw std::runtime_error(detail::csv_location(source, line_number, f.column) + "the number " +
                                 detail::quoted(f.text) + " in column '" + table.columns[c] +
                                 "' is out of the range of a double");
      }
      if (result.ec != std::errc() || result.ptr != last || first == last) {
        throw std::runtime_error(detail::csv_location(source, line_number, f.column) + "expected a number in column '" +
                                 table.columns[c] + "', got " + detail::quoted(f.text));
      }
      if (!options.allow_non_finite && !(value - value == 0.0)) {
        throw std::runtime_error(detail::csv_location(source, line_number, f.column) + "column '" + table.columns[c] +
                                 "' holds " + detail::quoted(f.text) + ": NaN and infinities are not accepted");
      }
      flat.push_back(value);
    }
    table.line_numbers.push_back(line_number);
  }
  if (!have_header) {
    throw std::runtime_error(source + ": empty file: expected a header row of column names, then rows of numbers");
  }
  const auto rows = static_cast<Eigen::Index>(table.line_numbers.size());
  if (rows < options.min_rows) {
    std::ostringstream os;
    os << source << ": expected at least " << options.min_rows << " data row(s) after the header, got " << rows;
    throw std::runtime_error(os.str());
  }
  const auto cols = static_cast<Eigen::Index>(table.columns.size());
  table.values =
      Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(flat.data(), rows, cols);
  return table;
}

inline CsvTable read_csv(const std::string& path, const CsvReadOptions& options) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open the file for reading");
  // A regular file is read into one buffer of its size; a stream without a size (a pipe) through a
  // string stream.
  std::string text;
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  if (size >= 0) {
    in.seekg(0, std::ios::beg);
    text.resize(static_cast<std::size_t>(size));
    in.read(text.data(), static_cast<std::streamsize>(size));
    if (in.bad() || in.gcount() != static_cast<std::streamsize>(size)) {
      throw std::runtime_error(path + ": read error");
    }
  } else {
    in.clear();
    std::ostringstream buffer;
    buffer << in.rdbuf();
    if (in.bad()) throw std::runtime_error(path + ": read error");
    text = buffer.str();
  }
  return parse_csv(text, path, options);
}

inline std::string format_number(double value) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  return std::string(buffer, result.ptr);
}

inline std::string format_csv(const std::vector<std::string>& columns,
                              const Eigen::Ref<const Eigen::MatrixXd>& values) {
  if (static_cast<Eigen::Index>(columns.size()) != values.cols()) {
    std::ostringstream os;
    os << "format_csv: " << columns.size() << " column names for a matrix with " << values.cols() << " columns";
    throw std::invalid_argument(os.str());
  }
  std::string text;
  for (std::size_t c = 0; c < columns.size(); ++c) {
    const std::string& name = columns[c];
    if (name.empty() || name.find_first_of(",\n\r") != std::string::npos || name.front() == '#' ||
        detail::trim_blanks(name).size() != name.size()) {
      throw std::invalid_argument("format_csv: column name " + detail::quoted(name) +
                                  " cannot be written: it is empty, holds a comma or a line break, starts with #,"
                                  " or has blanks at an end");
    }
    text += (c ? "," : "") + columns[c];
  }
  text += '\n';
  for (Eigen::Index r = 0; r < values.rows(); ++r) {
    for (Eigen::Index c = 0; c < values.cols(); ++c) {
      if (c) text += ',';
      text += format_number(values(r, c));
    }
    text += '\n';
  }
  return text;
}

inline void write_file_atomically(const std::string& path, std::string_view text) {
  const std::string temporary = path + ".rlfd-partial";
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error(path + ": cannot open the file for writing");
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
    out.flush();
    if (!out) {
      out.close();
      std::remove(temporary.c_str());
      throw std::runtime_error(path + ": write error");
    }
  }
  if (std::rename(temporary.c_str(), path.c_str()) != 0) {
    std::remove(temporary.c_str());
    throw std::runtime_error(path + ": cannot move the written file into place");
  }
}

inline void write_csv(const std::string& path, const std::vector<std::string>& columns,
                      const Eigen::Ref<const Eigen::MatrixXd>& values) {
  write_file_atomically(path, format_csv(columns, values));
}

}  // namespace rlfd
