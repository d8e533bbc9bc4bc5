// The one nanoflann k-d tree type of symfm6d: exact search over the columns of a 3×N Eigen matrix
// (float or double). Header-only.
#pragma once

#include <Eigen/Core>
#include <nanoflann.hpp>

#include <cstdint>

namespace symfm6d::geometry {

/// nanoflann dataset adaptor over the columns of a 3×N matrix that outlives the tree.
template <typename Scalar>
struct PointColumnsAdaptor {
  const Eigen::Matrix<Scalar, 3, Eigen::Dynamic>* points = nullptr;
  size_t kdtree_get_point_count() const { return static_cast<size_t>(points->cols()); }
  Scalar kdtree_get_pt(size_t index, size_t dim) const {
    return (*points)(static_cast<Eigen::Index>(dim), static_cast<Eigen::Index>(index));
  }
  template <class BoundingBox>
  bool kdtree_get_bbox(BoundingBox& /*bbox*/) const {
    return false;  // Let nanoflann compute it.
  }
};

/// A static 3-D k-d tree with uint32 indices (squared L2 distances).
template <typename Scalar>
using KdTree3 = nanoflann::KDTreeSingleIndexAdaptor<
    nanoflann::L2_Simple_Adaptor<Scalar, PointColumnsAdaptor<Scalar>, Scalar, uint32_t>,
    PointColumnsAdaptor<Scalar>,
    3,
    uint32_t>;

}  // namespace symfm6d::geometry
