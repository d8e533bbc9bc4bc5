#include "symfm6d/core/random.h"

#include <cstdlib>

namespace symfm6d::core {
namespace {
uint64_t g_seed = 0;
}  // namespace

Rng& GlobalRng() {
  static Rng rng(0);
  return rng;
}

void SeedEverything(uint64_t seed) {
  g_seed = seed;
  GlobalRng().seed(seed);
  std::srand(static_cast<unsigned>(seed & 0xffffffffu));
}

uint64_t CurrentSeed() { return g_seed; }

uint64_t DeriveSeed(uint64_t base, uint64_t stream) {
  uint64_t z = base + 0x9e3779b97f4a7c15ull * (stream + 1);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

}  // namespace symfm6d::core
