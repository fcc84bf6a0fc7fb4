// Tests of rlfd/core/assert.hpp: the helpers throw the right exception type with the concatenated message.
#include "rlfd/core/assert.hpp"

#include <catch2/catch.hpp>

#include <stdexcept>
#include <string>

TEST_CASE("make_message concatenates streamed arguments", "[core][assert]") {
  CHECK(rlfd::make_message("demonstration ", 3, ": sample ", 17, " is NaN") == "demonstration 3: sample 17 is NaN");
  CHECK(rlfd::make_message() == std::string());
  CHECK(rlfd::make_message(0.125, '/', std::string("x")) == "0.125/x");
}

TEST_CASE("check_argument and check_runtime throw only when the condition fails", "[core][assert]") {
  CHECK_NOTHROW(rlfd::check_argument(true, "never shown"));
  CHECK_NOTHROW(rlfd::check_runtime(true, "never shown"));
  CHECK_THROWS_AS(rlfd::check_argument(false, "bad input ", 1), std::invalid_argument);
  CHECK_THROWS_WITH(rlfd::check_argument(false, "bad input ", 1), "bad input 1");
  CHECK_THROWS_AS(rlfd::check_runtime(false, "fit failed"), std::runtime_error);
  CHECK_THROWS_WITH(rlfd::check_runtime(false, "fit failed after ", 100, " iterations"),
                    "fit failed after 100 iterations");
  CHECK_THROWS_AS(rlfd::throw_invalid_argument("x"), std::invalid_argument);
  CHECK_THROWS_AS(rlfd::throw_runtime_error("y"), std::runtime_error);
}
