// SPDX-License-Identifier: Apache-2.0
#include "engine/io/zlib_inflate.h"

#include <zlib.h>

#include <limits>

namespace xmpvo {

bool InflateZlib(std::string_view compressed, size_t expected_size, char* out, std::string* why) {
  if (expected_size > MaxInflatedSize(compressed.size())) {
    *why = std::to_string(compressed.size()) + " compressed bytes cannot inflate to " +
           std::to_string(expected_size);
    return false;
  }
  // One inflate call with the whole input and output, in chunks only if uInt is smaller.
  z_stream zs{};
  if (inflateInit(&zs) != Z_OK) {
    *why = "zlib inflateInit failed";
    return false;
  }
  constexpr size_t kChunk = std::numeric_limits<uInt>::max();
  char none = 0;  // zlib refuses a null output buffer, even for an empty stream
  zs.next_out = reinterpret_cast<Bytef*>(expected_size == 0 ? &none : out);
  zs.avail_out = expected_size == 0 ? 1 : 0;  // a byte there is caught as a size mismatch
  size_t in_pos = 0, out_pos = 0;
  int rc = Z_OK;
  while (rc == Z_OK) {
    if (zs.avail_in == 0 && in_pos < compressed.size()) {
      size_t n = std::min(kChunk, compressed.size() - in_pos);
      zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(compressed.data() + in_pos));
      zs.avail_in = static_cast<uInt>(n);
      in_pos += n;
    }
    if (zs.avail_out == 0 && out_pos < expected_size) {
      size_t n = std::min(kChunk, expected_size - out_pos);
      zs.next_out = reinterpret_cast<Bytef*>(out + out_pos);
      zs.avail_out = static_cast<uInt>(n);
      out_pos += n;
    }
    uInt in_before = zs.avail_in, out_before = zs.avail_out;
    rc = inflate(&zs, Z_NO_FLUSH);
    if (rc == Z_BUF_ERROR ||
        (rc == Z_OK && zs.avail_in == in_before && zs.avail_out == out_before)) {
      // No progress: either the input ended or the output is full before the stream end.
      rc = Z_BUF_ERROR;
      break;
    }
  }
  size_t produced = static_cast<size_t>(zs.total_out);
  const char* msg = zs.msg;
  inflateEnd(&zs);
  if (rc == Z_STREAM_END && produced == expected_size) return true;
  if (rc == Z_STREAM_END) {
    *why = "block inflated to " + std::to_string(produced) + " bytes, expected " +
           std::to_string(expected_size);
  } else if (rc == Z_BUF_ERROR) {
    *why =
        produced >= expected_size
            ? "block inflates to more than the expected " + std::to_string(expected_size) + " bytes"
            : "compressed block ends early (inflated " + std::to_string(produced) + " of " +
                  std::to_string(expected_size) + " bytes)";
  } else {
    *why = std::string("zlib data error") + (msg ? std::string(": ") + msg : std::string());
  }
  return false;
}

}  // namespace xmpvo
