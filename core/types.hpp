#pragma once
// Basic vector type shared by the whole engine. SI units everywhere.
#include <Eigen/Core>
#include <cstdint>

namespace pb {

using Vec3 = Eigen::Vector3d;

inline Vec3 zero_vec() { return Vec3::Zero(); }

}  // namespace pb
