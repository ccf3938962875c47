// SPDX-License-Identifier: Apache-2.0
// `xmpvo merge-manifests`: one manifest from the manifests of `xmpvo run --frames` parts of
// one job (jobs/flythrough/manifest.h MergeManifests).
#include <cstdio>

#include "jobs/cli/commands.h"
#include "jobs/flythrough/manifest.h"

namespace xmpvo {

namespace {

int RunMerge(const Args& args) {
  if (!args.Has("out")) return BadInput("merge-manifests: --out FILE is required");
  std::vector<Manifest> parts;
  for (const std::string& path : args.positional()) {
    Result<Manifest> m = ReadManifest(path);
    if (!m.ok()) return BadInput(m.message());
    parts.push_back(std::move(m).value());
  }
  Result<Manifest> merged = MergeManifests(parts, args.positional());
  if (!merged.ok()) return BadInput(merged.message());
  if (Status w = WriteManifest(args.Get("out"), merged.value()); !w.ok())
    return BadInput(w.message());
  const nlohmann::ordered_json j = ManifestJson(merged.value());
  std::vector<uint32_t> missing;
  std::vector<bool> seen(merged->num_frames, false);
  for (const FrameRecord& f : merged->frames)
    if (f.ok && f.index < seen.size()) seen[f.index] = true;
  for (uint32_t i = 0; i < seen.size(); ++i)
    if (!seen[i]) missing.push_back(i);
  if (args.Has("json")) {
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    std::printf("%s: %zu frames of %u from %zu manifests%s\n", args.Get("out").c_str(),
                merged->frames.size(), merged->num_frames, parts.size(),
                missing.empty() ? " (complete)" : "");
    if (!missing.empty()) {
      std::string list;
      for (size_t k = 0; k < missing.size() && k < 20; ++k)
        list += (k ? ", " : "") + std::to_string(missing[k]);
      if (missing.size() > 20) list += ", ...";
      std::printf("missing or failed: %zu frames (%s)\n", missing.size(), list.c_str());
    }
  }
  return kExitOk;
}

}  // namespace

const Command& MergeManifestsCommand() {
  static const Command command{
      {"merge-manifests",
       "Merge the manifests of 'xmpvo run --frames' parts of one job into one manifest.",
       "MANIFEST.json... --out FILE [--json]",
       "All manifests must come from the same job (same job_hash: same mesh content, camera\n"
       "path, sorter, render and audit settings). Frames are merged by index; where two\n"
       "manifests list one frame, an ok record wins over a failed one. The result lists the\n"
       "frames still missing; `complete` is true when every frame of the job is there and ok.",
       {{"out", "FILE", "the merged manifest (written atomically)"},
        {"json", "", "print the merged manifest"}},
       1,
       100000},
      RunMerge};
  return command;
}

}  // namespace xmpvo
