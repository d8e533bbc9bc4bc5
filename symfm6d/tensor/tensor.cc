#include "symfm6d/tensor/tensor.h"

#include "symfm6d/core/random.h"

#include <sstream>

namespace symfm6d::tensor {

std::string ShapeString(at::IntArrayRef sizes) {
  std::ostringstream stream;
  stream << "[";
  for (size_t i = 0; i < sizes.size(); ++i) stream << (i ? ", " : "") << sizes[i];
  stream << "]";
  return stream.str();
}

bool ShapeMatches(const torch::Tensor& t, const std::vector<int64_t>& expected) {
  if (!t.defined() || t.dim() != static_cast<int64_t>(expected.size())) return false;
  for (size_t i = 0; i < expected.size(); ++i) {
    if (expected[i] >= 0 && t.size(static_cast<int64_t>(i)) != expected[i]) return false;
  }
  return true;
}

void CheckShape(const torch::Tensor& t,
                const std::vector<int64_t>& expected,
                const std::string& what) {
  SYMFM6D_CHECK(t.defined(), what, ": tensor is undefined");
  SYMFM6D_CHECK(ShapeMatches(t, expected), what, ": expected shape ", ShapeString(expected),
                ", got ", ShapeString(t.sizes()));
}

torch::Device ParseDevice(const std::string& name) {
  SYMFM6D_CHECK(name == "cpu" || name == "cuda" || name.rfind("cuda:", 0) == 0, "unknown device '",
                name, "' (expected cpu, cuda or cuda:N)");
  if (name == "cpu") return torch::Device(torch::kCPU);
  SYMFM6D_CHECK(
      torch::cuda::is_available(), "device '", name,
      "' requested but CUDA is not available (this LibTorch build or machine has no GPU); "
      "use --device cpu");
  torch::Device device(name);
  SYMFM6D_CHECK(
      !device.has_index() || device.index() < static_cast<int>(torch::cuda::device_count()),
      "device '", name, "': only ", torch::cuda::device_count(), " CUDA device(s)");
  return device;
}

void SeedEverything(uint64_t seed) {
  core::SeedEverything(seed);
  torch::manual_seed(seed);
  if (torch::cuda::is_available()) torch::cuda::manual_seed_all(seed);
}

torch::Tensor PointsToTensor(const Eigen::Matrix3Xf& points) {
  // Eigen is column-major, so the 3×N data is N consecutive xyz triples: exactly [N, 3] row-major.
  return torch::from_blob(const_cast<float*>(points.data()), {points.cols(), 3}, torch::kFloat32)
      .clone();
}

Eigen::Matrix3Xf TensorToPoints(const torch::Tensor& points) {
  CheckShape(points, {-1, 3}, "TensorToPoints: points");
  const torch::Tensor cpu = points.to(torch::kCPU, torch::kFloat32).contiguous();
  Eigen::Matrix3Xf out(3, cpu.size(0));
  std::memcpy(out.data(), cpu.data_ptr<float>(), sizeof(float) * 3 * cpu.size(0));
  return out;
}

}  // namespace symfm6d::tensor
