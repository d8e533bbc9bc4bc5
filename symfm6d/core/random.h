// Seeding of every random number generator symfm6d uses.
#pragma once

#include <cstdint>
#include <random>

namespace symfm6d::core {

using Rng = std::mt19937_64;

/// The process-wide generator for code that has no generator of its own. Not thread-safe: worker
/// threads must own a generator seeded from DeriveSeed().
Rng& GlobalRng();

/// Seeds GlobalRng() and std::rand. Layers with more generators (torch, OpenCV) offer their own
/// SeedEverything that calls this one; apps call the topmost.
void SeedEverything(uint64_t seed);

/// The seed the last SeedEverything() call used (0 before any call).
uint64_t CurrentSeed();

/// A well-mixed seed for stream `stream` (a worker, a scene, a sample) derived from `base`
/// (SplitMix64), so that parallel work is deterministic whatever the scheduling.
uint64_t DeriveSeed(uint64_t base, uint64_t stream);

}  // namespace symfm6d::core
