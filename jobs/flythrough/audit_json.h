// SPDX-License-Identifier: Apache-2.0
// The JSON object of an audit's counts, shared by `xmpvo sort --audit`, `xmpvo render
// --audit` (an AuditResult) and the manifest's frame records (a FrameAudit, which adds its
// stride, mode and fallback rays after these), so all report the same names in the same order.
#pragma once

#include <nlohmann/json.hpp>

namespace xmpvo {

template <class Audit>
nlohmann::ordered_json AuditJson(const Audit& a) {
  return {{"rays", a.rays},
          {"rays_hit", a.rays_hit},
          {"violating_rays", a.violating_rays},
          {"violating_pairs", a.violating_pairs},
          {"ambiguous_rays", a.ambiguous_rays},
          {"missing_cells", a.missing_cells},
          {"audit_ms", a.audit_ms}};
}

}  // namespace xmpvo
