// SPDX-License-Identifier: Apache-2.0
// The JSON object of an audit's counts, shared by `xmpvo sort --audit` and `xmpvo render
// --audit` so both report the same names in the same order.
#pragma once

#include <nlohmann/json.hpp>

#include "engine/audit/order_audit.h"

namespace xmpvo {

inline nlohmann::ordered_json AuditJson(const AuditResult& a) {
  return {{"rays", a.rays},
          {"rays_hit", a.rays_hit},
          {"violating_rays", a.violating_rays},
          {"violating_pairs", a.violating_pairs},
          {"ambiguous_rays", a.ambiguous_rays},
          {"missing_cells", a.missing_cells},
          {"audit_ms", a.audit_ms}};
}

}  // namespace xmpvo
