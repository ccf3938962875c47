// SPDX-License-Identifier: Apache-2.0
// What every JSON document xmpvo reads (jobs, transfer functions, manifests) must satisfy
// beyond the grammar, checked on the text before nlohmann parses it. Without the depth
// bound, 100,000 nested brackets crash the process: nlohmann's dump() recurses once per
// level. Values quoted in messages go through Printable (text_scanner.h), 40 characters.
#pragma once

#include <string>
#include <string_view>

#include "engine/util/status.h"

namespace xmpvo {

inline constexpr int kMaxJsonDepth = 128;  // nested arrays and objects

// Refuses, as "SOURCE:LINE:COL: ...", nesting deeper than kMaxJsonDepth and a number
// outside the range of a double (e.g. 1e400). Grammar errors are left to the parser.
Status CheckJsonLimits(std::string_view text, const std::string& source);

}  // namespace xmpvo
