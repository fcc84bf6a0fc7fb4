#include "rlfd/io/csv.hpp"

#include "support/temp_dir.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <random>
#include <string>

namespace {

std::string error_of(const std::string& text, const rlfd::CsvReadOptions& options = {}) {
  try {
    (void)rlfd::parse_csv(text, "in.csv", options);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

bool file_exists(const std::string& path) { return std::ifstream(path).good(); }

}  // namespace

TEST_CASE("parse_csv reads a header, comments, blanks and CRLF lines", "[io][csv]") {
  const auto table = rlfd::parse_csv("# a comment\n t , x,y\r\n\n0, 1.5 ,-2\n  # another\n1e-3,+4,5E2\n", "in.csv");
  REQUIRE(table.columns == std::vector<std::string>{"t", "x", "y"});
  REQUIRE(table.values.rows() == 2);
  Eigen::MatrixXd expected(2, 3);
  expected << 0, 1.5, -2, 1e-3, 4, 500;
  CHECK(table.values == expected);
  CHECK(table.line_numbers == std::vector<int>{4, 6});
  CHECK(table.column("y") == 2);
  CHECK_THROWS_WITH(table.column("z"), Catch::Contains("no column named 'z'") && Catch::Contains("t,x,y"));
}

TEST_CASE("parse_csv errors name the file, line, column and what was expected", "[io][csv]") {
  CHECK_THAT(error_of(""), Catch::Contains("in.csv: empty file"));
  CHECK_THAT(error_of("# only a comment\n"), Catch::Contains("empty file"));
  CHECK_THAT(error_of("t,x\n"), Catch::Contains("at least 1 data row"));
  CHECK_THAT(error_of("t,x\n1,2\n3\n"), Catch::Contains("in.csv:3:1: expected 2 columns as in the header, got 1"));
  CHECK_THAT(error_of("t,x\n1,2,3\n"), Catch::Contains("in.csv:2:1: expected 2 columns"));
  CHECK_THAT(error_of("t,x\n1, abc\n"), Catch::Contains("in.csv:2:4: expected a number in column 'x', got 'abc'"));
  CHECK_THAT(error_of("t,x\n1,2x\n"), Catch::Contains("got '2x'"));
  CHECK_THAT(error_of("t,x\n1,\n"), Catch::Contains("in.csv:2:3: expected a number in column 'x', got an empty field"));
  CHECK_THAT(error_of("t,x\n1,nan\n"), Catch::Contains("NaN and infinities are not accepted"));
  CHECK_THAT(error_of("t,x\n1,-inf\n"), Catch::Contains("NaN and infinities are not accepted"));
  CHECK_THAT(error_of("t,x\n1,1e999\n"), Catch::Contains("out of the range of a double"));
  CHECK_THAT(error_of("t,,x\n"), Catch::Contains("in.csv:1:3: expected a column name"));
  CHECK_THAT(error_of("t,x,t\n1,2,3\n"), Catch::Contains("column name 't' appears twice"));
  CHECK_THAT(error_of(std::string("t,x\n1,2\0\n", 9)), Catch::Contains("NUL byte"));
  rlfd::CsvReadOptions lenient;
  lenient.allow_non_finite = true;
  lenient.min_rows = 0;
  CHECK(error_of("t,x\n1,nan\n", lenient).empty());
  CHECK(error_of("t,x\n", lenient).empty());
}

TEST_CASE("CSV round trips are exact for every double", "[io][csv]") {
  std::mt19937_64 rng(7);
  std::uniform_int_distribution<std::uint64_t> bits;
  Eigen::MatrixXd values(200, 3);
  for (Eigen::Index i = 0; i < values.size(); ++i) {
    double v;
    do {
      const std::uint64_t b = bits(rng);
      std::memcpy(&v, &b, sizeof v);
    } while (!std::isfinite(v));
    values(i) = v;
  }
  values(0, 0) = std::numeric_limits<double>::denorm_min();
  values(0, 1) = -0.0;
  values(0, 2) = std::numeric_limits<double>::max();
  values(1, 0) = 0.1;
  const rlfd::test::TempDir dir;
  const std::string tmp = dir.file("table.csv");
  rlfd::write_csv(tmp, {"a", "b", "c"}, values);
  const auto table = rlfd::read_csv(tmp);
  std::remove(tmp.c_str());
  REQUIRE(table.values.rows() == values.rows());
  for (Eigen::Index i = 0; i < values.size(); ++i) {
    INFO("entry " << i);
    REQUIRE(std::memcmp(&table.values(i), &values(i), sizeof(double)) == 0);
  }
}

TEST_CASE("write_csv refuses bad names and leaves no partial file", "[io][csv]") {
  const rlfd::test::TempDir dir;
  const std::string tmp = dir.file("table.csv");
  CHECK_THROWS_WITH(rlfd::write_csv(tmp, {"a", "b,c"}, Eigen::MatrixXd::Zero(1, 2)), Catch::Contains("'b,c'"));
  CHECK_THROWS_WITH(rlfd::write_csv(tmp, {"a"}, Eigen::MatrixXd::Zero(1, 2)), Catch::Contains("1 column names"));
  CHECK_FALSE(file_exists(tmp));
  CHECK_FALSE(file_exists(tmp + ".rlfd-partial"));
  CHECK_THROWS_WITH(rlfd::write_csv("/nonexistent-dir/x.csv", {"a"}, Eigen::MatrixXd::Zero(1, 1)),
                    Catch::Contains("/nonexistent-dir/x.csv: cannot open the file for writing"));
  CHECK_THROWS_WITH(rlfd::read_csv("/nonexistent-dir/x.csv"), Catch::Contains("cannot open the file for reading"));
}
