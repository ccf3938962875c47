// SPDX-License-Identifier: Apache-2.0
// Reading a JSON document key by key with the JSON path of every value, so each complaint
// names where it is ("camera.keyframes[3].eye: expected 3 numbers, e.g. [1, 2, 3]").
// Errors are collected, not thrown: a job file with several mistakes gets them all in one
// message. The one way xmpvo reads JSON: job files (jobs/flythrough/job_spec.h), manifests
// and frame records (jobs/flythrough/manifest.h: --resume, merge-manifests, MPI ranks),
// opacity presets (render/colormap.h) and benchmark jobs (jobs/bench/). What users write is
// checked with JsonObject::Finish (a misspelt key is an error); what xmpvo wrote and reads
// back (records) lets unknown keys through, so older versions read newer records.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/util/status.h"

namespace xmpvo {

// Parses `text` (named `source` in messages). Syntax errors give the line and column;
// a key repeated in one object is refused (nlohmann would silently keep the last one).
Result<nlohmann::json> ParseJsonText(const std::string& text, const std::string& source);

// "a.b" / "a[3]": the path of a member or element below `path` ("" is the root).
std::string JsonMember(const std::string& path, const std::string& key);
std::string JsonElement(const std::string& path, size_t index);

class JsonErrors {
 public:
  explicit JsonErrors(std::string source) : source_(std::move(source)) {}
  void Add(const std::string& path, const std::string& what);
  // A message that names its source and path already (e.g. from a nested parser).
  void AddMessage(const std::string& message);
  bool ok() const { return messages_.empty(); }
  // "SOURCE: PATH: WHAT" (or an AddMessage) per error, one per line (at most 20, then a count).
  Status status() const;

  // Typed reads: false (with an error recorded) when `v` does not fit.
  bool Number(const nlohmann::json& v, const std::string& path, double* out);
  // A number in [lo, hi]; `open_lo` / `open_hi` exclude the end.
  bool NumberIn(const nlohmann::json& v, const std::string& path, double lo, double hi,
                bool open_lo, bool open_hi, double* out);
  bool Integer(const nlohmann::json& v, const std::string& path, int64_t lo, int64_t hi,
               int64_t* out);
  bool Bool(const nlohmann::json& v, const std::string& path, bool* out);
  bool String(const nlohmann::json& v, const std::string& path, std::string* out);
  // Exactly 3 finite numbers.
  bool Vec3(const nlohmann::json& v, const std::string& path, std::array<double, 3>* out);
  // One of `choices` (the message lists them).
  bool Choice(const nlohmann::json& v, const std::string& path,
              const std::vector<std::string>& choices, std::string* out);

 private:
  std::string source_;
  std::vector<std::string> messages_;
};

// The members of one JSON object, taken one by one; Finish() refuses the keys nobody
// took, listing the accepted ones (a misspelt key is an error, never silently ignored).
class JsonObject {
 public:
  // Records an error when `v` is not an object (then every Get returns nullptr).
  JsonObject(const nlohmann::json& v, std::string path, JsonErrors* errors);
  // The member, or nullptr when absent. `key` becomes an accepted key either way.
  const nlohmann::json* Get(const std::string& key);
  std::string Path(const std::string& key) const { return JsonMember(path_, key); }
  const std::string& path() const { return path_; }
  bool valid() const { return object_ != nullptr; }
  void Finish();

 private:
  const nlohmann::json* object_ = nullptr;
  std::string path_;
  JsonErrors* errors_;
  std::vector<std::string> accepted_;
};

}  // namespace xmpvo
