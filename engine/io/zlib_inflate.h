// SPDX-License-Identifier: Apache-2.0
// Inflating zlib streams (RFC 1950, as zlib's compress2 writes them), for the compressed
// blocks of VTK XML files.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace xmpvo {

// The most bytes a zlib stream of `compressed_size` bytes can inflate to (deflate's best
// ratio is about 1032:1), so a size claimed by a file can be checked before allocating.
inline size_t MaxInflatedSize(size_t compressed_size) { return compressed_size * 1032 + 64; }

// Inflates `compressed` into exactly `expected_size` bytes at `out`. False when the stream
// is corrupt, ends early or inflates to another size; `*why` then says which.
bool InflateZlib(std::string_view compressed, size_t expected_size, char* out, std::string* why);

}  // namespace xmpvo
