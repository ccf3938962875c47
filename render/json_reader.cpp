// SPDX-License-Identifier: Apache-2.0
#include "render/json_reader.h"

#include <cmath>

#include "engine/io/json_limits.h"
#include "engine/io/text_scanner.h"

namespace xmpvo {

namespace {

const char* TypeName(const nlohmann::json& v) {
  if (v.is_null()) return "null";
  if (v.is_boolean()) return "a boolean";
  if (v.is_number()) return "a number";
  if (v.is_string()) return "a string";
  if (v.is_array()) return "an array";
  return "an object";
}

// 200 rather than nlohmann's 200.0; other numbers as nlohmann prints them.
std::string Fmt(double x) {
  if (x == std::floor(x) && std::abs(x) < 1e15) return std::to_string(int64_t(x));
  nlohmann::json j = x;
  return j.dump();
}

}  // namespace

Result<nlohmann::json> ParseJsonText(const std::string& text, const std::string& source) {
  if (Status s = CheckJsonLimits(text, source); !s.ok()) return s;
  // Duplicate keys: one set of keys per open object.
  std::vector<std::set<std::string>> open;
  std::string duplicate;
  auto callback = [&](int, nlohmann::json::parse_event_t event, nlohmann::json& parsed) {
    using E = nlohmann::json::parse_event_t;
    if (event == E::object_start) {
      open.emplace_back();
    } else if (event == E::object_end) {
      if (!open.empty()) open.pop_back();
    } else if (event == E::key && !open.empty() && duplicate.empty()) {
      const std::string key = parsed.get<std::string>();
      if (!open.back().insert(key).second) duplicate = key;
    }
    return true;
  };
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text, callback, /*allow_exceptions=*/true, /*ignore_comments=*/false);
  } catch (const nlohmann::json::out_of_range& e) {  // CheckJsonLimits should catch these
    return Status::Error(source + ": invalid JSON: " + e.what());
  } catch (const nlohmann::json::parse_error& e) {
    // Byte offset -> line and column (1-based).
    const size_t byte = e.byte == 0 ? 0 : std::min<size_t>(e.byte - 1, text.size());
    size_t line = 1, col = 1;
    for (size_t i = 0; i < byte; ++i) {
      if (text[i] == '\n') {
        ++line;
        col = 1;
      } else {
        ++col;
      }
    }
    std::string what = e.what();
    // nlohmann's message starts with "[json.exception.parse_error.101] parse error at line
    // L, column C: ..."; keep the part after the position.
    if (size_t p = what.find(": syntax error"); p != std::string::npos) what = what.substr(p + 2);
    return Status::Error(source + ":" + std::to_string(line) + ":" + std::to_string(col) +
                         ": invalid JSON: " + what);
  }
  if (!duplicate.empty())
    return Status::Error(source + ": key \"" + Printable(duplicate) +
                         "\" appears twice in one object; keep one");
  return j;
}

std::string JsonMember(const std::string& path, const std::string& key) {
  return path.empty() ? key : path + "." + key;
}

std::string JsonElement(const std::string& path, size_t index) {
  return path + "[" + std::to_string(index) + "]";
}

void JsonErrors::Add(const std::string& path, const std::string& what) {
  messages_.push_back(source_ + ": " + (path.empty() ? std::string("(top level)") : path) + ": " +
                      what);
}

void JsonErrors::AddMessage(const std::string& message) { messages_.push_back(message); }

Status JsonErrors::status() const {
  if (messages_.empty()) return Status::Ok();
  std::string out;
  const size_t shown = std::min<size_t>(messages_.size(), 20);
  for (size_t i = 0; i < shown; ++i) out += (i ? "\n" : "") + messages_[i];
  if (messages_.size() > shown)
    out +=
        "\n" + source_ + ": ... and " + std::to_string(messages_.size() - shown) + " more errors";
  return Status::Error(out);
}

bool JsonErrors::Number(const nlohmann::json& v, const std::string& path, double* out) {
  if (!v.is_number()) {
    Add(path, std::string("expected a number, got ") + TypeName(v));
    return false;
  }
  const double x = v.get<double>();
  if (!std::isfinite(x)) {
    Add(path, "expected a finite number");
    return false;
  }
  *out = x;
  return true;
}

bool JsonErrors::NumberIn(const nlohmann::json& v, const std::string& path, double lo, double hi,
                          bool open_lo, bool open_hi, double* out) {
  double x = 0;
  if (!Number(v, path, &x)) return false;
  const bool below = open_lo ? !(x > lo) : !(x >= lo);
  const bool above = open_hi ? !(x < hi) : !(x <= hi);
  if (below || above) {
    std::string range;
    if (std::isinf(hi))
      range = std::string(open_lo ? "greater than " : "at least ") + Fmt(lo);
    else
      range = "from " + Fmt(lo) + (open_lo ? " (exclusive)" : "") + " to " + Fmt(hi) +
              (open_hi ? " (exclusive)" : "");
    Add(path, Fmt(x) + " is out of range: expected a number " + range);
    return false;
  }
  *out = x;
  return true;
}

bool JsonErrors::Integer(const nlohmann::json& v, const std::string& path, int64_t lo, int64_t hi,
                         int64_t* out) {
  const bool integral =
      v.is_number_integer() ||
      (v.is_number_float() && std::isfinite(v.get<double>()) &&
       v.get<double>() == std::floor(v.get<double>()) && std::abs(v.get<double>()) < 9e15);
  if (!integral) {
    Add(path, std::string("expected an integer, got ") +
                  (v.is_number() ? "the fraction " + v.dump() : TypeName(v)));
    return false;
  }
  int64_t x = 0;
  if (v.is_number_unsigned() && v.get<uint64_t>() > uint64_t(INT64_MAX))
    x = INT64_MAX;
  else
    x = v.is_number_float() ? int64_t(v.get<double>()) : v.get<int64_t>();
  if (x < lo || x > hi) {
    Add(path, v.dump() + " is out of range: expected an integer from " + std::to_string(lo) +
                  " to " + std::to_string(hi));
    return false;
  }
  *out = x;
  return true;
}

bool JsonErrors::Bool(const nlohmann::json& v, const std::string& path, bool* out) {
  if (!v.is_boolean()) {
    Add(path, std::string("expected true or false, got ") + TypeName(v));
    return false;
  }
  *out = v.get<bool>();
  return true;
}

bool JsonErrors::String(const nlohmann::json& v, const std::string& path, std::string* out) {
  if (!v.is_string()) {
    Add(path, std::string("expected a string, got ") + TypeName(v));
    return false;
  }
  *out = v.get<std::string>();
  return true;
}

bool JsonErrors::Vec3(const nlohmann::json& v, const std::string& path,
                      std::array<double, 3>* out) {
  bool good = v.is_array() && v.size() == 3;
  if (good)
    for (const nlohmann::json& x : v)
      good = good && x.is_number() && std::isfinite(x.get<double>());
  if (!good) {
    Add(path, "expected 3 numbers, e.g. [1, 2.5, -3], got " +
                  (v.is_array() ? "an array of " + std::to_string(v.size()) +
                                      (v.size() == 3 ? " values that are not all numbers" : "")
                                : std::string(TypeName(v))));
    return false;
  }
  for (int k = 0; k < 3; ++k) (*out)[k] = v[k].get<double>();
  return true;
}

bool JsonErrors::Choice(const nlohmann::json& v, const std::string& path,
                        const std::vector<std::string>& choices, std::string* out) {
  std::string list;
  for (const std::string& c : choices) list += (list.empty() ? "\"" : ", \"") + c + "\"";
  if (!v.is_string()) {
    Add(path, std::string("expected one of ") + list + ", got " + TypeName(v));
    return false;
  }
  const std::string s = v.get<std::string>();
  for (const std::string& c : choices)
    if (c == s) {
      *out = s;
      return true;
    }
  const std::string shown = Printable(s);  // a named value: GCC 12 warns on "..." + temporary
  Add(path, "\"" + shown + "\" is not one of " + list);
  return false;
}

JsonObject::JsonObject(const nlohmann::json& v, std::string path, JsonErrors* errors)
    : path_(std::move(path)), errors_(errors) {
  if (v.is_object())
    object_ = &v;
  else
    errors_->Add(path_, std::string("expected an object {...}, got ") + TypeName(v));
}

const nlohmann::json* JsonObject::Get(const std::string& key) {
  accepted_.push_back(key);
  if (!object_) return nullptr;
  auto it = object_->find(key);
  return it == object_->end() ? nullptr : &*it;
}

void JsonObject::Finish() {
  if (!object_) return;
  for (auto it = object_->begin(); it != object_->end(); ++it) {
    bool known = false;
    for (const std::string& a : accepted_) known = known || a == it.key();
    if (known) continue;
    std::string list;
    for (const std::string& a : accepted_) list += (list.empty() ? "" : ", ") + a;
    errors_->Add(JsonMember(path_, Printable(it.key())), "unknown key; accepted here: " + list);
  }
}

}  // namespace xmpvo
