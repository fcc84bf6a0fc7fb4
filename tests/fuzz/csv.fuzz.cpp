// libFuzzer target for the CSV reader: any input must either parse or throw std::runtime_error with a
// message; a parsed table must survive format_csv -> parse_csv unchanged, bit for bit.
#include "rlfd/io/csv.hpp"

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  rlfd::CsvTable table;
  try {
    table = rlfd::parse_csv(text, "fuzz.csv");
  } catch (const std::runtime_error& e) {
    if (std::strlen(e.what()) == 0) std::abort();  // every error explains itself
    return 0;
  }
  std::string again;
  try {
    again = rlfd::format_csv(table.columns, table.values);
  } catch (const std::invalid_argument&) {
    return 0;  // a header name that cannot be written back (e.g. holds '#') is refused, not mangled
  }
  const rlfd::CsvTable reread = rlfd::parse_csv(again, "fuzz-again.csv");
  if (reread.columns != table.columns || reread.values.rows() != table.values.rows() ||
      reread.values.cols() != table.values.cols() ||
      std::memcmp(reread.values.data(), table.values.data(),
                  sizeof(double) * static_cast<std::size_t>(table.values.size())) != 0) {
    std::abort();
  }
  return 0;
}
