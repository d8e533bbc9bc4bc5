#include "symfm6d/models/input_contract.h"

#include "symfm6d/core/check.h"

namespace symfm6d::models {

int64_t InputContract::PointsPerViewMultiple() const {
  int64_t multiple = 1;
  for (int i = 0; i < kLayers; ++i) multiple *= sub_sampling;
  return multiple;
}

int64_t InputContract::LastLayerPoints(int64_t points) const {
  return points / PointsPerViewMultiple();
}

void InputContract::Check() const {
  SYMFM6D_CHECK(knn >= 1, "model.knn must be >= 1, got ", knn);
  SYMFM6D_CHECK(sub_sampling >= 1 && sub_sampling <= 16,
                "model.sub_sampling must be in [1, 16], got ", sub_sampling);
  SYMFM6D_CHECK(point_features == kPreprocessedPointFeatures, "model.point_features is ",
                point_features, ", but preprocessing builds ", kPreprocessedPointFeatures,
                " features per point (xyz, rgb, normal): set point_features: ",
                kPreprocessedPointFeatures, " in the model configuration");
}

InputContract InputContractOf(const ModelOptions& options) {
  InputContract contract;
  contract.knn = options.knn();
  contract.sub_sampling = options.sub_sampling();
  contract.point_features = options.point_features();
  return contract;
}

}  // namespace symfm6d::models
