// SPDX-License-Identifier: Apache-2.0
// The limits on JSON input (engine/io/json_limits.h), and a seeded fuzz of job and
// transfer-function texts: every mutation parses or is refused with a message that names
// the source and stays short (no recursion on deep nesting, no value quoted in full).
#include "engine/io/json_limits.h"

#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "jobs/flythrough/job_spec.h"
#include "render/json_reader.h"
#include "render/transfer_function.h"

namespace xmpvo {
namespace {

TEST(JsonLimits, DepthIsBoundedWithLineAndColumn) {
  const std::string ok = std::string(kMaxJsonDepth, '[') + std::string(kMaxJsonDepth, ']');
  EXPECT_TRUE(CheckJsonLimits(ok, "a.json").ok());
  const std::string deep = "{\"a\":\n " + std::string(kMaxJsonDepth, '[') + "]";
  const Status s = CheckJsonLimits(deep, "a.json");
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.message().rfind("a.json:2:" + std::to_string(kMaxJsonDepth + 1) + ": JSON nested", 0),
            0u)
      << s.message();
  // Brackets inside strings (escaped quotes too) do not count.
  EXPECT_TRUE(CheckJsonLimits("[\"" + std::string(1000, '[') + "\\\"[\"]", "a.json").ok());
}

TEST(JsonLimits, NumbersBeyondADoubleAreRefused) {
  for (const char* n : {"1e400", "-1e400", "123456789e305", "1E+999"}) {
    const Status s = CheckJsonLimits(std::string("{\"x\": ") + n + "}", "n.json");
    ASSERT_FALSE(s.ok()) << n;
    EXPECT_EQ(s.message().rfind("n.json:1:7: the number ", 0), 0u) << s.message();
  }
  for (const char* n : {"1e308", "-1.7e308", "1e-400", "0", "-0.5e-3"})
    EXPECT_TRUE(CheckJsonLimits(std::string("{\"x\": ") + n + "}", "n.json").ok()) << n;
  const Result<nlohmann::json> j = ParseJsonText("{\n \"x\": 1e400}", "j.json");
  ASSERT_FALSE(j.ok());
  EXPECT_EQ(j.message().rfind("j.json:2:7: the number 1e400", 0), 0u) << j.message();
}

// Seeded mutations: deep nesting, huge numbers, long strings and keys, cuts, garbage bytes.
std::string Mutate(const std::string& base, std::mt19937& rng) {
  std::string s = base;
  auto at = [&] { return std::uniform_int_distribution<size_t>(0, s.size())(rng); };
  switch (rng() % 7) {
    case 0: {
      const size_t n = 100 + rng() % 100000;
      s.insert(at(), std::string(n, rng() % 2 ? '[' : '{'));
      break;
    }
    case 1:
      s.insert(at(), rng() % 2 ? "1e400" : "-9e999");
      break;
    case 2: {  // a long string value or key
      const size_t p = s.find('"', at());
      if (p != std::string::npos) s.insert(p + 1, std::string(20000 + rng() % 50000, 'k'));
      break;
    }
    case 3:
      s.resize(at());
      break;
    case 4:
      for (int i = 0; i < 4 && !s.empty(); ++i) s[at() % s.size()] = char(rng() % 256);
      break;
    case 5: {  // a deep but well-formed value
      const size_t n = 200 + rng() % 2000;
      const size_t p = s.find(": ", at());
      if (p != std::string::npos)
        s.insert(p + 2, std::string(n, '[') + "1" + std::string(n, ']') + ", \"zz\": ");
      break;
    }
    default: {  // a number replaced by a huge or tiny one
      const size_t p = s.find_first_of("0123456789", at());
      if (p != std::string::npos) s.replace(p, 1, rng() % 2 ? "1e309" : "2e-400");
      break;
    }
  }
  return s;
}

constexpr const char* kJob = R"({"mesh": "builtin:box,cells=1000",
  "camera": {"frames": 3, "orbit": {"elevation": 30, "turns": 1}},
  "sort": {"method": "xmpvo", "grid": 20},
  "render": {"size": [32, 24], "fov": 40,
             "transfer_function": {"points": [[0, 0, 0, 1, 0.1], [1, 1, 0, 0, 0.5]]}},
  "audit": {"every": 0}})";

constexpr const char* kTf = R"({"points": [[0, 0, 0, 1, 0.1], [0.5, 0, 1, 0, 0.2], [1, 1, 0, 0, 0.5]],
  "unit_length": 0.5})";

// Long values and keys where they are wrong: each message quotes at most 40 characters
// of them (README, Reliability), not the 100,000.
TEST(JsonLimits, MessagesQuoteAtMost40CharactersOfAValue) {
  const std::string longest(100000, 'x');
  const std::string run41(41, 'x');
  const std::string cases[] = {
      R"({"mesh": "builtin:box,cells=1000", "camera": {"frames": 2}, "render": {"pixel_type": ")" +
          longest + R"("}})",
      R"({"mesh": "builtin:box,cells=1000", "camera": {"frames": 2}, ")" + longest + R"(": 1})",
      R"({"mesh": "builtin:box,cells=1000", "camera": {"frames": 2}, "sort": {"method": ")" +
          longest + R"("}})"};
  for (const std::string& text : cases) {
    const std::string message = ParseJobText(text, "long.json").message();
    ASSERT_FALSE(message.empty());
    EXPECT_EQ(message.rfind("long.json", 0), 0u) << message.substr(0, 300);
    EXPECT_EQ(message.find(run41), std::string::npos) << message.substr(0, 300);
    EXPECT_LT(message.size(), 2000u) << message.substr(0, 300);
  }
  const std::string tf = R"({"points": [[0, 0, 0, 1, 0.1]], "colormap": ")" + longest + R"("})";
  const std::string message = ParseTransferFunction(tf, "long_tf.json").message();
  ASSERT_FALSE(message.empty());
  EXPECT_EQ(message.find(run41), std::string::npos) << message.substr(0, 300);
}

TEST(JsonLimits, FuzzedJobsAndTransferFunctionsParseOrFailNamingTheSource) {
  std::mt19937 rng(19190);
  int refused = 0;
  for (int i = 0; i < 300; ++i) {
    const bool job = i % 2 == 0;
    const std::string text = Mutate(job ? kJob : kTf, rng);
    const std::string source = job ? "fuzz_job.json" : "fuzz_tf.json";
    const std::string message = job ? ParseJobText(text, source).message()
                                    : ParseTransferFunction(text, source).message();
    if (message.empty()) continue;
    ++refused;
    ASSERT_EQ(message.rfind(source, 0), 0u) << i << ": " << message.substr(0, 300);
    // 20 errors at most, each quoting at most 40 characters of a value.
    EXPECT_LT(message.size(), 8000u) << i << ": " << message.substr(0, 300);
  }
  EXPECT_GT(refused, 150);
}

}  // namespace
}  // namespace xmpvo
