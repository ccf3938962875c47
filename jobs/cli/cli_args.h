// SPDX-License-Identifier: Apache-2.0
// Command-line parsing for the xmpvo subcommands: declared options, clear errors (exit 2),
// and generated --help text. Every subcommand accepts --threads N and --help.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "engine/util/status.h"

namespace xmpvo {

struct OptionSpec {
  std::string name;        // without the leading "--"
  std::string value_name;  // empty: a flag without a value
  std::string help;
};

struct CommandSpec {
  std::string name;
  std::string summary;              // one line for `xmpvo --help`
  std::string usage;                // e.g. "MESH [--json]"
  std::string details;              // paragraphs after the option list
  std::vector<OptionSpec> options;  // --threads and --help are added to every command
  size_t min_positional = 0, max_positional = 0;
};

class Args {
 public:
  // Parses the arguments after the subcommand name. `--name=value` and `--name value`
  // are both accepted; a repeated option keeps the last value.
  static Result<Args> Parse(const CommandSpec& spec, const std::vector<std::string>& argv);

  bool Has(const std::string& name) const { return values_.count(name) > 0; }
  std::string Get(const std::string& name, const std::string& fallback = "") const;
  // Integer option in [lo, hi]; an error names the option and the accepted range.
  Result<int64_t> GetInt(const std::string& name, int64_t fallback, int64_t lo, int64_t hi) const;
  const std::vector<std::string>& positional() const { return positional_; }

 private:
  std::map<std::string, std::string> values_;
  std::vector<std::string> positional_;
};

std::string CommandHelp(const CommandSpec& spec);

}  // namespace xmpvo
