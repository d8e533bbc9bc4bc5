// mesh::ReadMesh on an arbitrary .ply file (written to a scratch folder; textures and material
// libraries it names are looked up there and are absent).
#include "symfm6d/core/check.h"
#include "symfm6d/mesh/mesh_io.h"

#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = symfm6d::fuzz::ScratchDir() + "/model.ply";
  symfm6d::fuzz::WriteBytes(path, data, size);
  try {
    symfm6d::mesh::ReadMesh(path, 0.001);
  } catch (const symfm6d::core::Error&) {
  }
  return 0;
}
