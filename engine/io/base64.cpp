// SPDX-License-Identifier: Apache-2.0
#include "engine/io/base64.h"

#include <algorithm>
#include <array>
#include <cstdint>

namespace xmpvo {

namespace {

constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
constexpr int8_t kSpace = -2, kPad = -3, kBad = -1;

constexpr std::array<int8_t, 256> MakeTable() {
  std::array<int8_t, 256> t{};
  for (auto& v : t) v = kBad;
  for (int i = 0; i < 64; ++i) t[static_cast<unsigned char>(kAlphabet[i])] = static_cast<int8_t>(i);
  for (char c : {' ', '\t', '\n', '\r', '\v', '\f'}) t[static_cast<unsigned char>(c)] = kSpace;
  t['='] = kPad;
  return t;
}
constexpr std::array<int8_t, 256> kTable = MakeTable();

}  // namespace

bool DecodeBase64(std::string_view text, size_t max_bytes, std::string& out, size_t* error_pos) {
  const size_t start_size = out.size();
  // Write into a buffer sized for the most the text can give, then trim: no push_back.
  size_t limit = std::min(max_bytes, MaxBase64DecodedSize(text.size()));
  out.resize(start_size + limit + 3);
  char* dst = out.data() + start_size;
  size_t n = 0;        // bytes written
  uint32_t group = 0;  // sextets of the current group, high first
  int have = 0;        // sextets in `group`
  int pads = 0;        // '=' seen in the current group
  size_t i = 0;
  auto push = [&](char ch) {
    if (n == out.size() - start_size)
      out.resize(out.size() * 2 + 16), dst = out.data() + start_size;
    dst[n++] = ch;
  };
  for (; i < text.size() && n < max_bytes; ++i) {
    if (have == 0 && i + 4 <= text.size()) {
      // Fast path: a whole group of four alphabet characters.
      int8_t a = kTable[static_cast<unsigned char>(text[i])];
      int8_t b = kTable[static_cast<unsigned char>(text[i + 1])];
      int8_t c = kTable[static_cast<unsigned char>(text[i + 2])];
      int8_t d = kTable[static_cast<unsigned char>(text[i + 3])];
      if ((a | b | c | d) >= 0 && n + 3 <= out.size() - start_size) {
        uint32_t g = static_cast<uint32_t>(a) << 18 | static_cast<uint32_t>(b) << 12 |
                     static_cast<uint32_t>(c) << 6 | static_cast<uint32_t>(d);
        dst[n] = static_cast<char>(g >> 16);
        dst[n + 1] = static_cast<char>((g >> 8) & 0xFF);
        dst[n + 2] = static_cast<char>(g & 0xFF);
        n += 3;
        i += 3;
        continue;
      }
    }
    int8_t v = kTable[static_cast<unsigned char>(text[i])];
    if (v == kSpace) continue;
    if (v == kBad || (v == kPad && have < 2) || (v >= 0 && pads > 0)) {
      *error_pos = i;
      out.resize(start_size + n);
      return false;
    }
    if (v == kPad) {
      ++pads;
      v = 0;
    }
    group = (group << 6) | static_cast<uint32_t>(v);
    if (++have == 4) {
      push(static_cast<char>((group >> 16) & 0xFF));
      if (pads < 2) push(static_cast<char>((group >> 8) & 0xFF));
      if (pads < 1) push(static_cast<char>(group & 0xFF));
      group = 0;
      have = pads = 0;
    }
  }
  bool ok = true;
  if (have == 1) {  // one sextet cannot hold a byte
    *error_pos = i;
    ok = false;
  } else if (have >= 2 && pads == 0) {  // an unpadded last group
    group <<= 6 * (4 - have);
    push(static_cast<char>((group >> 16) & 0xFF));
    if (have == 3) push(static_cast<char>((group >> 8) & 0xFF));
  } else if (have >= 2) {  // "xx=" without its last '='
    *error_pos = i;
    ok = false;
  }
  out.resize(start_size + n);
  return ok;
}

std::string EncodeBase64(std::string_view bytes) {
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  size_t i = 0;
  auto byte = [&](size_t k) { return static_cast<uint32_t>(static_cast<unsigned char>(bytes[k])); };
  for (; i + 3 <= bytes.size(); i += 3) {
    uint32_t g = byte(i) << 16 | byte(i + 1) << 8 | byte(i + 2);
    for (int s = 18; s >= 0; s -= 6) out.push_back(kAlphabet[(g >> s) & 63]);
  }
  if (size_t rest = bytes.size() - i; rest > 0) {
    uint32_t g = byte(i) << 16 | (rest == 2 ? byte(i + 1) << 8 : 0);
    out.push_back(kAlphabet[(g >> 18) & 63]);
    out.push_back(kAlphabet[(g >> 12) & 63]);
    out.push_back(rest == 2 ? kAlphabet[(g >> 6) & 63] : '=');
    out.push_back('=');
  }
  return out;
}

}  // namespace xmpvo
