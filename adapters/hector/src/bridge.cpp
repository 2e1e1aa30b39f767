// hector_bridge: Hector SLAM's HectorSlamProcessor (hector_slam_lib: multi-resolution
// log-odds grids, Gauss-Newton scan matching to the map), fed scan by scan, as a pybind11
// extension. The library is the original's headers. What the adapter adds is what ROS's
// hector_mapping node (hector_mapping/src/HectorMappingRos.cpp) does around it with its
// launch file's settings: the scan as laser_geometry's projectLaser makes it (range cutoff 30 m)
// filtered by rosPointCloudToDataContainer (laser_min_dist, laser_max_dist, the close points
// behind the laser, laser_z_min/max) and moved into the base frame (use_tf_scan_transformation),
// the last scan-match pose as each scan's start estimate (Hector uses no odometry), and the map
// of publishMap (free 0, occupied 100, else -1).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <iostream>  // map/OccGridMapUtil.h uses std::cout without including it
#include <memory>
#include <stdexcept>
#include <vector>

#include "slam_main/HectorSlamProcessor.h"

namespace py = pybind11;

namespace
{
struct Params
{
	double map_resolution, map_start_x, map_start_y;
	int map_size, map_multi_res_levels;
	double update_factor_free, update_factor_occupied;
	double map_update_distance_thresh, map_update_angle_thresh;
	double laser_min_dist, laser_max_dist, laser_z_min_value, laser_z_max_value;
};

using Ranges = py::array_t<float, py::array::c_style | py::array::forcecast>;

// projectLaser (laser_geometry, range_cutoff 30 m: min(30, range_max)), then
// rosPointCloudToDataContainer: points in the base frame, scaled to map cells. Not in the
// original's path: NaN readings fail every comparison and are dropped, as there.
void toContainer(
	const Ranges& ranges, double angle_min, double angle_increment, double range_min,
	double range_max, const std::vector<double>& laser_pose, const Params& p, float scale,
	hectorslam::DataContainer& out, std::vector<Eigen::Vector2f>* points = nullptr)
{
	const auto r = ranges.unchecked<1>();
	const double cutoff = std::min(30.0, range_max);
	const float sqr_min = static_cast<float>(p.laser_min_dist * p.laser_min_dist);
	const float sqr_max = static_cast<float>(p.laser_max_dist * p.laser_max_dist);
	const double c = std::cos(laser_pose[2]), s = std::sin(laser_pose[2]);
	out.clear();
	out.setOrigo(Eigen::Vector2f(laser_pose[0], laser_pose[1]) * scale);
	for (py::ssize_t i = 0; i < r.shape(0); i++)
	{
		const float range = r(i);
		if (!(range < cutoff && range >= range_min)) continue;
		const double a = angle_min + angle_increment * static_cast<double>(i);
		const float x = static_cast<float>(std::cos(a) * range);  // laser_geometry: float32
		const float y = static_cast<float>(std::sin(a) * range);
		const float dist_sqr = x * x + y * y;
		if (!(dist_sqr > sqr_min && dist_sqr < sqr_max)) continue;
		if (x < 0.0f && dist_sqr < 0.50f) continue;
		// planar laser: its z in its own frame is 0, inside (laser_z_min_value, laser_z_max_value)
		if (!(0.0 > p.laser_z_min_value && 0.0 < p.laser_z_max_value)) continue;
		const Eigen::Vector2f base(
			static_cast<float>(laser_pose[0] + c * x - s * y),
			static_cast<float>(laser_pose[1] + s * x + c * y));
		out.add(base * scale);
		if (points) points->push_back(base);
	}
}

class Hector
{
   public:
	explicit Hector(const Params& p) : m_p(p)
	{
		m_slam = std::make_unique<hectorslam::HectorSlamProcessor>(
			static_cast<float>(p.map_resolution), p.map_size, p.map_size,
			Eigen::Vector2f(p.map_start_x, p.map_start_y), p.map_multi_res_levels);
		m_slam->setUpdateFactorFree(static_cast<float>(p.update_factor_free));
		m_slam->setUpdateFactorOccupied(static_cast<float>(p.update_factor_occupied));
		m_slam->setMapUpdateMinDistDiff(static_cast<float>(p.map_update_distance_thresh));
		m_slam->setMapUpdateMinAngleDiff(static_cast<float>(p.map_update_angle_thresh));
	}

	// One scan: the base pose in the map frame (scanCallback: the start estimate is the last
	// scan-match pose; odometry is not used).
	py::tuple process(
		const Ranges& ranges, double angle_min, double angle_increment, double range_min,
		double range_max, std::vector<double> laser_pose)
	{
		if (laser_pose.size() != 3) throw std::invalid_argument("laser_pose must be [x, y, yaw]");
		toContainer(ranges, angle_min, angle_increment, range_min, range_max, laser_pose, m_p,
					m_slam->getScaleToMap(), m_container);
		m_slam->update(m_container, m_slam->getLastScanMatchPose());
		const Eigen::Vector3f pose = m_slam->getLastScanMatchPose();
		return py::make_tuple(pose.x(), pose.y(), pose.z());
	}

	// publishMap: free 0, occupied 100, else -1; origin getWorldCoords(0) - half a cell
	// (setServiceGetMapData). Cropped to the cells some scan updated (the original publishes the
	// whole map_size^2 grid).
	py::object map() const
	{
		const hectorslam::GridMap& g = m_slam->getGridMap(0);
		const int W = g.getSizeX(), H = g.getSizeY();
		int x0 = W, y0 = H, x1 = -1, y1 = -1;
		for (int y = 0; y < H; y++)
			for (int x = 0; x < W; x++)
			{
				const int i = y * W + x;
				if (g.isFree(i) || g.isOccupied(i))
					x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
			}
		if (x1 < 0) return py::none();
		const int w = x1 - x0 + 1, h = y1 - y0 + 1;
		py::array_t<int8_t> data({static_cast<py::ssize_t>(h), static_cast<py::ssize_t>(w)});
		auto d = data.mutable_unchecked<2>();
		for (int y = 0; y < h; y++)
			for (int x = 0; x < w; x++)
			{
				const int i = (y0 + y) * W + (x0 + x);
				d(y, x) = g.isFree(i) ? int8_t(0) : (g.isOccupied(i) ? int8_t(100) : int8_t(-1));
			}
		const float cell = g.getCellLength();
		Eigen::Vector2f origin(g.getWorldCoords(Eigen::Vector2f::Zero()));
		origin.array() -= cell * 0.5f;
		py::dict out;
		out["resolution"] = cell;
		out["origin_x"] = origin.x() + x0 * cell;
		out["origin_y"] = origin.y() + y0 * cell;
		out["data"] = data;
		return out;
	}

   private:
	Params m_p;
	std::unique_ptr<hectorslam::HectorSlamProcessor> m_slam;
	hectorslam::DataContainer m_container;
};

// The library's own reading of the converted scan: its container's points back in metres (the
// scan matcher and the map update take them as map cells / scale), in the base frame.
py::array_t<double> scanPoints(
	const Ranges& ranges, double angle_min, double angle_increment, double range_min,
	double range_max, std::vector<double> laser_pose, const Params& p)
{
	if (laser_pose.size() != 3) throw std::invalid_argument("laser_pose must be [x, y, yaw]");
	hectorslam::HectorSlamProcessor slam(
		static_cast<float>(p.map_resolution), 64, 64, Eigen::Vector2f(0.5f, 0.5f), 1);
	const float scale = slam.getScaleToMap();
	hectorslam::DataContainer container;
	toContainer(ranges, angle_min, angle_increment, range_min, range_max, laser_pose, p, scale, container);
	py::array_t<double> out({static_cast<py::ssize_t>(container.getSize()), py::ssize_t{2}});
	auto o = out.mutable_unchecked<2>();
	for (int i = 0; i < container.getSize(); i++)
	{
		const Eigen::Vector2f v = container.getVecEntry(i) / scale;
		o(i, 0) = v.x(), o(i, 1) = v.y();
	}
	return out;
}

}  // namespace

PYBIND11_MODULE(hector_bridge, m)
{
	m.doc() = "Hector SLAM's HectorSlamProcessor run as ROS's hector_mapping runs it, scan by scan.";
	py::class_<Params>(m, "Params")
		.def(py::init<>())
#define FIELD(name) .def_readwrite(#name, &Params::name)
		FIELD(map_resolution) FIELD(map_start_x) FIELD(map_start_y) FIELD(map_size)
		FIELD(map_multi_res_levels) FIELD(update_factor_free) FIELD(update_factor_occupied)
		FIELD(map_update_distance_thresh) FIELD(map_update_angle_thresh) FIELD(laser_min_dist)
		FIELD(laser_max_dist) FIELD(laser_z_min_value) FIELD(laser_z_max_value);
#undef FIELD
	m.def("scan_points", &scanPoints, py::arg("ranges"), py::arg("angle_min"),
		  py::arg("angle_increment"), py::arg("range_min"), py::arg("range_max"),
		  py::arg("laser_pose"), py::arg("params"));
	py::class_<Hector>(m, "Hector")
		.def(py::init<const Params&>(), py::arg("params"))
		.def("process", &Hector::process, py::arg("ranges"), py::arg("angle_min"),
			 py::arg("angle_increment"), py::arg("range_min"), py::arg("range_max"),
			 py::arg("laser_pose"))
		.def("map", &Hector::map);
}
