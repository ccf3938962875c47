// Process-wide allocator policy for long-running, frame-after-frame work.
#pragma once

namespace xmpvo {

// Keeps freed memory in the process instead of returning it to the kernel, so per-frame
// buffers of a few MB are not page-faulted in again every frame: on the VMs measured here
// a first touch costs ~16 us per 4 KiB page (a fresh 4 MB buffer: 16-24 ms, more than a
// whole centroid sort of 1M cells). Call once at the start of main().
void KeepFreedMemory();

}  // namespace xmpvo
