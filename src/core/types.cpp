#include "meshreel/types.h"

namespace meshreel {

AlignedBox3 bounding_box(const MatrixX3f& points) {
  AlignedBox3 box;
  if (points.rows() == 0) return box;
  box.min = points.colwise().minCoeff().transpose();
  box.max = points.colwise().maxCoeff().transpose();
  box.empty = false;
  return box;
}

}  // namespace meshreel
