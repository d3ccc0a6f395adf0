// A file that uses the k-d tree through meshreel/kdtree.h: nanoflann stays behind the pimpl.
#include "meshreel/kdtree.h"

int nearest_index(const meshreel::KdTree& tree, const Eigen::Vector3f& q) { return tree.nearest(q).index; }
