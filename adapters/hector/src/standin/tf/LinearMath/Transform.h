// Stand-in for ROS 1's tf/LinearMath/Transform.h, the one ROS header hector_slam_lib includes
// (util/UtilFunctions.h). The library uses it only in getYawFromQuat, a helper for its ROS
// node that this adapter never calls: these few declarations make the header compile without
// ROS. Ours, not ROS's code.
#ifndef SLAM_BENCH_HECTOR_STANDIN_TF_TRANSFORM_H
#define SLAM_BENCH_HECTOR_STANDIN_TF_TRANSFORM_H

#include <cmath>

namespace geometry_msgs
{
struct Quaternion
{
	double x = 0, y = 0, z = 0, w = 1;
};
}  // namespace geometry_msgs

namespace tf
{
struct Quaternion
{
	Quaternion(double x_, double y_, double z_, double w_) : x(x_), y(y_), z(z_), w(w_) {}
	double x, y, z, w;
};
inline double getYaw(const Quaternion& q)
{
	return std::atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z));
}
}  // namespace tf

#endif
