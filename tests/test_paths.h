// Paths tests use: the real meshes beside the checkout and the built xmpvo binary.
#pragma once

#include <string>

namespace xmpvo::test {

inline std::string SharedMesh(const std::string& name) {
  return std::string(XMPVO_SOURCE_DIR) + "/../shared/meshes/" + name;
}
inline std::string XmpvoBinary() { return XMPVO_BINARY; }

}  // namespace xmpvo::test
