// The rank of a neighbour candidate as one 64-bit integer, shared by the preprocessing's exact
// searches (KdTree, SelfKnn) so that they rank, and break ties, alike. Internal to
// symfm6d/preprocess.
#pragma once

#include <cstdint>
#include <cstring>

namespace symfm6d::preprocess {

/// The squared distance (>= 0, whose float bits order as integers) above the index in the cloud:
/// ties go to the lower index, and one integer comparison ranks.
inline uint64_t RankKey(float squared_distance, uint32_t index) {
  uint32_t bits;
  std::memcpy(&bits, &squared_distance, sizeof bits);
  return static_cast<uint64_t>(bits) << 32 | index;
}
inline uint32_t KeyIndex(uint64_t key) { return static_cast<uint32_t>(key); }
inline float KeyDistance(uint64_t key) {
  const auto bits = static_cast<uint32_t>(key >> 32);
  float squared_distance;
  std::memcpy(&squared_distance, &bits, sizeof bits);
  return squared_distance;
}

}  // namespace symfm6d::preprocess
