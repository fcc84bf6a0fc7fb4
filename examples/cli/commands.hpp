#pragma once
// The `rlfd` subcommands. Each takes its arguments (after the subcommand name) and writes its summary
// to `out`; errors are thrown (UsageError for bad arguments, std::exception for bad data).

#include <ostream>
#include <string>
#include <vector>

namespace rlfd_cli {

struct Command {
  const char* name;
  const char* summary;
  const char* help;
  int (*run)(const std::vector<std::string>& args, std::ostream& out);
};

/// Every subcommand, in the order `rlfd --help` lists them.
const std::vector<Command>& commands();

int run_fk(const std::vector<std::string>& args, std::ostream& out);
int run_dtw(const std::vector<std::string>& args, std::ostream& out);
int run_align(const std::vector<std::string>& args, std::ostream& out);
int run_gmm_fit(const std::vector<std::string>& args, std::ostream& out);
int run_tpgmm_fit(const std::vector<std::string>& args, std::ostream& out);
int run_reproduce(const std::vector<std::string>& args, std::ostream& out);
int run_esf(const std::vector<std::string>& args, std::ostream& out);
int run_simulate(const std::vector<std::string>& args, std::ostream& out);

}  // namespace rlfd_cli
