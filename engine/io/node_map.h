// SPDX-License-Identifier: Apache-2.0
// NodeMap: node id (as written in a file) -> 0-based vertex index. Ids are usually 1..N,
// so a dense table serves them; a hash map takes sparse or huge ids, so nothing is ever
// allocated by an id's value.
#pragma once

#include <algorithm>
#include <cstdint>
#include <unordered_map>
#include <vector>

namespace xmpvo {

class NodeMap {
 public:
  static constexpr uint32_t kNone = 0xFFFFFFFFu;

  // `expected` (the node count) must already be bounded by the file size.
  void Init(uint64_t expected) { dense_limit_ = 2 * expected + 1024; }
  // False when the id is already mapped (a duplicate).
  bool Insert(uint64_t id, uint32_t index) {
    if (id < dense_limit_) {
      if (id >= dense_.size()) {
        uint64_t grown = std::max<uint64_t>(id + 1, 2 * static_cast<uint64_t>(dense_.size()));
        dense_.resize(static_cast<size_t>(std::min(grown, dense_limit_)), kNone);
      }
      if (dense_[id] != kNone) return false;
      dense_[id] = index;
      return true;
    }
    return sparse_.emplace(id, index).second;
  }
  // The index of `id`, or kNone.
  uint32_t Find(uint64_t id) const {
    if (id < dense_.size()) return dense_[id];
    if (id < dense_limit_) return kNone;
    auto it = sparse_.find(id);
    return it == sparse_.end() ? kNone : it->second;
  }

 private:
  std::vector<uint32_t> dense_;
  uint64_t dense_limit_ = 1024;
  std::unordered_map<uint64_t, uint32_t> sparse_;
};

}  // namespace xmpvo
