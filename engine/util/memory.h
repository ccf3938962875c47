// SPDX-License-Identifier: Apache-2.0
// Process-wide allocator policy for long-running, frame-after-frame work.
#pragma once

namespace xmpvo {

// Keeps freed memory in the process instead of returning it to the kernel, so per-frame
// buffers of a few MB are not page-faulted in again every frame: first touches of fresh
// pages cost more than a whole centroid sort (figures: docs/design-notes.md). Call once at
// the start of main().
void KeepFreedMemory();

}  // namespace xmpvo
