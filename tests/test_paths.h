// SPDX-License-Identifier: Apache-2.0
// What tests share: the real meshes beside the checkout and running the built xmpvo binary.
#pragma once

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace xmpvo::test {

inline std::string SharedMesh(const std::string& name) {
  return std::string(XMPVO_SOURCE_DIR) + "/../shared/meshes/" + name;
}
inline std::string XmpvoBinary() { return XMPVO_BINARY; }

struct CmdResult {
  int status = -1;  // exit status, -1 when the process did not exit normally
  std::string out;  // stdout (and stderr when merged)
};

// Runs `xmpvo ARGS` through the shell; stderr is dropped unless `merge_stderr`. `env`
// goes in front of the command (e.g. "XMPVO_TEST_STOP_AFTER=kill:2").
inline CmdResult Xmpvo(const std::string& args, bool merge_stderr = false,
                       const std::string& env = "") {
  const std::string cmd = env + (env.empty() ? "" : " ") + XmpvoBinary() + " " + args +
                          (merge_stderr ? " 2>&1" : " 2>/dev/null");
  CmdResult r;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
  const int st = pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

}  // namespace xmpvo::test
