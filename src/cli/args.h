// A small command-line parser shared by the subcommands: positional arguments, `--name value` options and
// `--flag` switches, with a user error (exit code 1, one line on stderr) for anything unknown.
#pragma once

#include <map>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "meshreel/units.h"

namespace meshreel::cli {

// Thrown for a user error; main() prints "meshreel <cmd>: <message>" and exits 1.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class Args {
 public:
  // `options` take a value; `flags` do not. Both are given without the leading "--".
  Args(const std::vector<std::string>& argv, const std::set<std::string>& options,
       const std::set<std::string>& flags);

  const std::vector<std::string>& positional() const { return positional_; }
  bool flag(const std::string& name) const { return flags_.count(name) > 0; }
  std::optional<std::string> get(const std::string& name) const;
  std::vector<std::string> get_all(const std::string& name) const;
  double get_double(const std::string& name, double fallback) const;
  int get_int(const std::string& name, int fallback) const;

 private:
  std::vector<std::string> positional_;
  std::multimap<std::string, std::string> values_;
  std::set<std::string> flags_;
};

// Comma-separated finite numbers ("1.5,-2,3e1"); a usage error naming --`name` and the bad item.
std::vector<double> number_list(const std::string& text, const std::string& name);

// Reads a unit option (mm, cm, m); empty when not given.
std::optional<Unit> unit_option(const Args& args, const std::string& name);

}  // namespace meshreel::cli
