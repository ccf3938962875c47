// SPDX-License-Identifier: Apache-2.0
#include "jobs/cli/cli_args.h"

#include <charconv>

namespace xmpvo {

namespace {

std::vector<OptionSpec> AllOptions(const CommandSpec& spec) {
  std::vector<OptionSpec> all = spec.options;
  all.push_back({"threads", "N", "worker threads (0 = all cores; default 0)"});
  all.push_back({"help", "", "print this help and exit"});
  return all;
}

}  // namespace

Result<Args> Args::Parse(const CommandSpec& spec, const std::vector<std::string>& argv) {
  const std::vector<OptionSpec> options = AllOptions(spec);
  Args args;
  for (size_t i = 0; i < argv.size(); ++i) {
    const std::string& a = argv[i];
    if (a.size() > 2 && a.compare(0, 2, "--") == 0) {
      std::string name = a.substr(2), value;
      bool inline_value = false;
      if (size_t eq = name.find('='); eq != std::string::npos) {
        value = name.substr(eq + 1);
        name = name.substr(0, eq);
        inline_value = true;
      }
      const OptionSpec* opt = nullptr;
      for (const OptionSpec& o : options)
        if (o.name == name) opt = &o;
      if (!opt)
        return Status::Error("xmpvo " + spec.name + ": unknown option '--" + name +
                             "'; see 'xmpvo " + spec.name + " --help'");
      if (opt->value_name.empty()) {
        if (inline_value)
          return Status::Error("xmpvo " + spec.name + ": option '--" + name + "' takes no value");
      } else if (!inline_value) {
        if (i + 1 >= argv.size())
          return Status::Error("xmpvo " + spec.name + ": option '--" + name + "' needs a value (" +
                               opt->value_name + ")");
        value = argv[++i];
      }
      args.values_[name] = value;
    } else {
      args.positional_.push_back(a);
    }
  }
  if (args.Has("help")) return args;
  if (args.positional_.size() < spec.min_positional ||
      args.positional_.size() > spec.max_positional)
    return Status::Error("xmpvo " + spec.name + ": expected " + spec.usage + "; see 'xmpvo " +
                         spec.name + " --help'");
  if (Result<int64_t> t = args.GetInt("threads", 0, 0, 4096); !t.ok()) return t.status();
  return args;
}

std::string Args::Get(const std::string& name, const std::string& fallback) const {
  auto it = values_.find(name);
  return it == values_.end() ? fallback : it->second;
}

Result<int64_t> Args::GetInt(const std::string& name, int64_t fallback, int64_t lo,
                             int64_t hi) const {
  auto it = values_.find(name);
  if (it == values_.end()) return fallback;
  int64_t v = 0;
  const std::string& s = it->second;
  auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || ptr != s.data() + s.size() || v < lo || v > hi)
    return Status::Error("--" + name + " " + s + ": expected an integer from " +
                         std::to_string(lo) + " to " + std::to_string(hi));
  return v;
}

std::string CommandHelp(const CommandSpec& spec) {
  std::string out =
      "usage: xmpvo " + spec.name + " " + spec.usage + "\n\n" + spec.summary + "\n\noptions:\n";
  for (const OptionSpec& o : AllOptions(spec)) {
    std::string left = "  --" + o.name + (o.value_name.empty() ? "" : " " + o.value_name);
    if (left.size() < 24)
      left.resize(24, ' ');
    else
      left += "\n" + std::string(24, ' ');
    out += left + o.help + "\n";
  }
  if (!spec.details.empty()) out += "\n" + spec.details + "\n";
  return out;
}

}  // namespace xmpvo
