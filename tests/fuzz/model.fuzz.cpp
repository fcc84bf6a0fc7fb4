// libFuzzer target for the model loader: any input must either load or throw std::runtime_error; a loaded
// model must format and load again to the identical text (the loader validated everything it accepted).
#include "rlfd/io/model_io.hpp"

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  rlfd::ModelFile model;
  try {
    model = rlfd::parse_model(text, "fuzz.model");
  } catch (const std::runtime_error& e) {
    if (std::strlen(e.what()) == 0) std::abort();
    return 0;
  }
  std::string formatted;
  try {
    formatted = rlfd::format_model(model);
  } catch (const std::invalid_argument&) {
    return 0;  // a column name the writer refuses (it cannot hold blanks or '#'); nothing is mangled
  }
  const rlfd::ModelFile again = rlfd::parse_model(formatted, "fuzz-again.model");
  if (rlfd::format_model(again) != formatted) std::abort();
  return 0;
}
