// SPDX-License-Identifier: Apache-2.0
#include "render/segment_integral.h"
#pragma GCC diagnostic ignored "-Wpsabi"  // vector helpers are inlined: no ABI crossing

namespace xmpvo {

__attribute__((target_clones("avx2", "default"))) uint32_t SegmentIntegral8Call(
    const TfPiece& piece, const float* s_front, const float* s_back, const float* length,
    uint32_t lanes, float rgba[4][8]) {
  return SegmentIntegral8(piece, s_front, s_back, length, lanes, rgba);
}

}  // namespace xmpvo
