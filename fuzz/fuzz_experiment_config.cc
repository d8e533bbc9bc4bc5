// engine::ParseExperimentConfig + ApplyOverrides + Check (what LoadExperimentConfig does for
// symfm6d_train / _eval / _infer) on arbitrary text. The input is YAML; a line "--set" splits
// off override lines (section.key=value, one per line) applied after it. A model file named in
// the YAML is looked up next to configs/train/ as for a real config.
#include "symfm6d/core/check.h"
#include "symfm6d/engine/experiment.h"

#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string input(reinterpret_cast<const char*>(data), size);
  const size_t split = input.find("\n--set\n");
  const std::string yaml = input.substr(0, split);
  std::vector<std::string> overrides;
  if (split != std::string::npos) {
    std::istringstream lines(input.substr(split + 7));
    for (std::string line; std::getline(lines, line);) overrides.push_back(line);
  }
  symfm6d::engine::ExperimentConfig config;
  try {
    symfm6d::engine::ParseExperimentConfig(yaml, "fuzz.yaml", SYMFM6D_CONFIG_DIR, config);
    symfm6d::engine::ApplyOverrides(overrides, config);
    config.Check();
    (void)config.ToYaml();
  } catch (const symfm6d::core::Error&) {
  }
  return 0;
}
