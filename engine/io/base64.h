// SPDX-License-Identifier: Apache-2.0
// Base64 (RFC 4648) for the binary DataArrays of VTK XML files.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace xmpvo {

// Decodes `text` and appends the bytes to `out`, stopping as soon as at least `max_bytes`
// bytes were appended (up to 2 more may come from the last group) or the text ends.
// Whitespace is skipped. A group padded with '=' may be followed by more groups: VTK
// encodes a compressed array's header and its blocks as two separately padded streams,
// and decoding the concatenation gives header and blocks back to back. A last group
// without padding is accepted. Returns false at a character that cannot be there;
// `*error_pos` is then its position in `text`.
bool DecodeBase64(std::string_view text, size_t max_bytes, std::string& out, size_t* error_pos);

// The most bytes `text_size` characters of base64 can decode to.
inline size_t MaxBase64DecodedSize(size_t text_size) { return text_size / 4 * 3 + 2; }

// Padded base64 of `bytes`, without line breaks.
std::string EncodeBase64(std::string_view bytes);

}  // namespace xmpvo
