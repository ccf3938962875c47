// SPDX-License-Identifier: Apache-2.0
// ByteReader: bounds-checked reads of binary sections, so a truncated or garbled binary
// file fails with "FILE: byte OFFSET: what" instead of reading past the end.
#pragma once

#include <bit>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>

#include "engine/io/parse_error.h"

namespace xmpvo {

class ByteReader {
 public:
  // `data` must outlive the reader; `base_offset` is its offset in the file.
  ByteReader(std::string_view data, std::string file, size_t base_offset = 0)
      : data_(data), file_(std::move(file)), base_(base_offset) {}

  // Reads one value of type T stored little- or big-endian.
  template <class T>
  T Read(bool big_endian, const char* what) {
    Need(sizeof(T), what);
    T value;
    std::memcpy(&value, data_.data() + pos_, sizeof(T));
    if (big_endian != (std::endian::native == std::endian::big)) value = ByteSwap(value);
    pos_ += sizeof(T);
    return value;
  }
  std::string_view Bytes(size_t n, const char* what) {
    Need(n, what);
    std::string_view out = data_.substr(pos_, n);
    pos_ += n;
    return out;
  }
  void Skip(size_t n, const char* what) { Need(n, what), pos_ += n; }
  void Need(size_t n, const char* what) const {
    if (n > data_.size() - pos_)
      Fail(std::string("truncated: ") + what + " needs " + std::to_string(n) + " bytes, " +
           std::to_string(data_.size() - pos_) + " left");
  }
  size_t pos() const { return pos_; }
  size_t offset() const { return base_ + pos_; }
  size_t remaining() const { return data_.size() - pos_; }
  const std::string& file_name() const { return file_; }
  [[noreturn]] void Fail(const std::string& what) const {
    throw ParseError(file_ + ": byte " + std::to_string(base_ + pos_) + ": " + what);
  }

  template <class T>
  static T ByteSwap(T value) {
    unsigned char b[sizeof(T)];
    std::memcpy(b, &value, sizeof(T));
    for (size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
    std::memcpy(&value, b, sizeof(T));
    return value;
  }

 private:
  std::string_view data_;
  std::string file_;
  size_t base_ = 0;
  size_t pos_ = 0;
};

}  // namespace xmpvo
