// SPDX-License-Identifier: Apache-2.0
// xmpvo_tf_bench: the cost of one TransferFunction::Integrate call (one splat fragment),
// per regime of segment: thin (typical cells, optical depth ~1e-3 .. 1e-1), crossing
// control points, thick (depth up to ~50), constant scalar. Single thread; prints ns per
// call. Not a test: timing belongs here, behaviour in tests/transfer_function_test.cpp.
// Usage: xmpvo_tf_bench [CALLS]   (default 2000000 per regime)
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

#include "engine/util/timer.h"
#include "render/transfer_function.h"

namespace {

struct Segment {
  float s_front, s_back, length;
};

}  // namespace

int main(int argc, char** argv) {
  using namespace xmpvo;
  const long calls = argc > 1 ? std::atol(argv[1]) : 2000000;
  if (calls <= 0) {
    std::fprintf(stderr, "usage: xmpvo_tf_bench [CALLS > 0]\n");
    return 2;
  }
  // The default transfer function on a field over [0, 1] in a mesh of diagonal 1.
  const TransferFunction tf = TransferFunction::Create(DefaultTransferFunction(), 0, 1, 1).value();
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> unit(0, 1);
  struct Regime {
    const char* name;
    float ds, length;  // scalar change and length scale of a segment (unit_length 0.02)
  };
  const Regime regimes[] = {{"thin", 0.005f, 0.002f},
                            {"crossing", 0.3f, 0.002f},
                            {"thick", 0.02f, 0.5f},
                            {"constant", 0.0f, 0.002f}};
  constexpr size_t kPool = 1 << 16;
  double sink = 0;
  for (const Regime& r : regimes) {
    std::vector<Segment> pool(kPool);
    for (Segment& s : pool) {
      s.s_front = unit(rng);
      s.s_back = s.s_front + r.ds * (2 * unit(rng) - 1);
      s.length = r.length * (0.5f + unit(rng));
    }
    Timer timer;
    for (long i = 0; i < calls; ++i) {
      const Segment& s = pool[size_t(i) & (kPool - 1)];
      sink += tf.Integrate(s.s_front, s.s_back, s.length)[3];
    }
    std::printf("%-9s %7.1f ns per Integrate\n", r.name, timer.ms() * 1e6 / double(calls));
  }
  std::printf("(checksum %.6g)\n", sink);
  return 0;
}
