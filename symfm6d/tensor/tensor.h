// Torch helpers shared by every torch layer: shape checks, devices, seeding, Eigen <-> tensor.
#pragma once

#include "symfm6d/core/check.h"

#include <Eigen/Core>
#include <torch/torch.h>

#include <cstdint>
#include <string>
#include <vector>

namespace symfm6d::tensor {

/// "[2, 3, 640]": a shape for messages.
std::string ShapeString(at::IntArrayRef sizes);

/// True when `t` has `expected.size()` dimensions and each size matches (−1 matches any size).
bool ShapeMatches(const torch::Tensor& t, const std::vector<int64_t>& expected);

/// Throws symfm6d::core::Error "<what>: expected shape [B, -1, 3], got [2, 5]" on a mismatch.
void CheckShape(const torch::Tensor& t,
                const std::vector<int64_t>& expected,
                const std::string& what);

/// Parses "cpu", "cuda" or "cuda:N". Throws when CUDA is asked for but not available in this
/// LibTorch build or machine, saying so.
torch::Device ParseDevice(const std::string& name);

/// Seeds symfm6d::core's generators and torch's CPU and CUDA generators.
void SeedEverything(uint64_t seed);

/// Copies a 3×N Eigen matrix into a float32 [N, 3] tensor (CPU).
torch::Tensor PointsToTensor(const Eigen::Matrix3Xf& points);
/// Copies a [N, 3] tensor (any float dtype, any device) into a 3×N Eigen matrix.
Eigen::Matrix3Xf TensorToPoints(const torch::Tensor& points);

}  // namespace symfm6d::tensor

/// SYMFM6D_CHECK_SHAPE(x, {B, -1, 3}) throws with the expression text and both shapes.
#define SYMFM6D_CHECK_SHAPE(tensor_expr, ...) \
  ::symfm6d::tensor::CheckShape((tensor_expr), std::vector<int64_t> __VA_ARGS__, #tensor_expr)
