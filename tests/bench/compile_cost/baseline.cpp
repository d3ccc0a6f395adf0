// Compile-cost baseline: what every MeshReel translation unit pays anyway (Eigen's core and a container).
#include <Eigen/Core>
#include <vector>

float touch(const std::vector<float>& v) { return v.empty() ? 0.0f : Eigen::Vector3f(v[0], 0, 0).norm(); }
