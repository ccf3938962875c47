// SPDX-License-Identifier: Apache-2.0
#include "engine/util/memory.h"

#include <malloc.h>

namespace xmpvo {

void KeepFreedMemory() {
  mallopt(M_MMAP_THRESHOLD, 1 << 30);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
}

}  // namespace xmpvo
