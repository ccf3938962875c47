// SPDX-License-Identifier: Apache-2.0
// The published colour-map tables (render/colormap_data.cpp, generated from matplotlib by
// tools/make_colormap_data.py): RGB in [0, 1] at `size` evenly spaced positions of [0, 1].
#pragma once

#include <span>

namespace xmpvo {

struct ColormapTable {
  const char* name;
  const char* source;  // who published it, where it was copied from, its licence
  const float (*rgb)[3];
  int size;  // entries; entry i is at s = i / (size - 1)
};

std::span<const ColormapTable> ColormapTables();

}  // namespace xmpvo
