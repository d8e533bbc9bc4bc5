// Access to the reference parity fixtures (../shared/reference/parity/<name>/{inputs,outputs}.pt):
// the folder comes from SYMFM6D_PARITY_DIR when set, else the shared folder beside the checkout.
#pragma once

#include "symfm6d/core/check.h"

#include <torch/torch.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <string>

namespace symfm6d::testing {

inline std::string ParityDir() {
  const char* env = std::getenv("SYMFM6D_PARITY_DIR");
  return env != nullptr ? std::string(env)
                        : std::string(SYMFM6D_SOURCE_DIR) + "/../shared/reference/parity";
}

/// The str → Tensor dict of a .pt file written by Python's torch.save. Throws naming the file.
inline std::map<std::string, torch::Tensor> LoadTensorDict(const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  SYMFM6D_CHECK(file.good(), path, ": cannot open parity fixture (set SYMFM6D_PARITY_DIR?)");
  const std::vector<char> bytes((std::istreambuf_iterator<char>(file)),
                                std::istreambuf_iterator<char>());
  const c10::IValue value = torch::pickle_load(bytes);
  SYMFM6D_CHECK(value.isGenericDict(), path, ": not a dict");
  std::map<std::string, torch::Tensor> out;
  for (const auto& entry : value.toGenericDict())
    out[entry.key().toStringRef()] = entry.value().toTensor();
  return out;
}

}  // namespace symfm6d::testing
