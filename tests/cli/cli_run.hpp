#pragma once
// Running the `rlfd` executable (path in RLFD_CLI_PATH) from a test: exit code, stdout, stderr, and the
// `name v1 v2 ...` lines of stdout by name.

#include "support/temp_dir.hpp"

#include <catch2/catch.hpp>

#include <sys/wait.h>

#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace rlfd {
namespace test {

struct CliRun {
  int exit_code = -1;
  std::string out;
  std::string err;
  std::map<std::string, std::vector<std::string>> values;  ///< `name v1 v2 ...` lines of stdout

  double number(const std::string& name, std::size_t i = 0) const {
    const auto it = values.find(name);
    if (it == values.end() || it->second.size() <= i) FAIL("no value '" << name << "' in the output:\n" << out);
    return std::stod(it->second[i]);
  }
  std::string text(const std::string& name) const {
    const auto it = values.find(name);
    if (it == values.end() || it->second.empty()) FAIL("no value '" << name << "' in the output:\n" << out);
    return it->second.front();
  }
};

inline std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

inline void write_text(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

/// Runs `rlfd ARGS` in a shell, capturing stdout and stderr.
inline CliRun rlfd_cli(const std::string& args) {
  const TempDir io;
  const std::string cmd = std::string("'") + RLFD_CLI_PATH + "' " + args + " >'" + io.file("out") + "' 2>'" +
                          io.file("err") + "' </dev/null";
  const int status = std::system(cmd.c_str());
  CliRun r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = read_text(io.file("out"));
  r.err = read_text(io.file("err"));
  std::istringstream lines(r.out);
  std::string line;
  while (std::getline(lines, line)) {
    std::istringstream words(line);
    std::string name, v;
    words >> name;
    while (words >> v) r.values[name].push_back(v);
  }
  return r;
}

}  // namespace test
}  // namespace rlfd
