// slam_constructor_bridge: OSLL slam-constructor's single-hypothesis SLAM (its tinySLAM and
// vinySLAM: one world, one scan matcher, one scan adder, all chosen by properties), fed scan by
// scan, as a pybind11 extension. Everything is the original's own code, built from its headers:
// the world comes from `init_1h_slam` (src/utils/init_slam.h), the properties from its
// FilePropertiesProvider (includes and all). What the adapter adds is what its ROS 1 node
// (src/ros/single_hypoth_slam_node.cpp and laser_scan_observer.h) does around it: the scan
// conversion of LaserScanObserver::msg2scan and the odometry delta it attaches to each scan.
//
// A property nobody reads is silently ignored by the original, so the provider given to
// init_1h_slam records every id asked for; the node turns an override that was not read into a
// start-up error. The original reports a bad value (an unknown scan matcher type, ...) by
// printing to stderr and calling std::exit: `check_config` builds the SLAM once in a forked
// child first, so such a configuration is an exception carrying that line, not a dead process.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fcntl.h>
#include <memory>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "utils/init_slam.h"
#include "utils/properties_providers.h"

namespace py = pybind11;
using Overrides = std::vector<std::pair<std::string, std::string>>;

namespace
{
// The original's properties (a file and its includes, then the overrides over them) behind the
// PropertiesProvider interface, remembering every id read. A value that does not parse is an
// error naming the property (the original's std::stod would say only "stod").
class RecordingProperties : public PropertiesProvider
{
   public:
	RecordingProperties(const std::string& path, const Overrides& overrides)
	{
		m_file.append_file_content(path);
		for (const auto& name : m_file.available_properties()) m_file_keys.insert(name);
		for (const auto& [k, v] : overrides) m_file.set_property(k, v);
	}
	int get_int(const std::string& id, int dflt) const override
	{
		return parsed(id, [&] { return m_file.get_int(id, dflt); });
	}
	double get_dbl(const std::string& id, double dflt) const override
	{
		return parsed(id, [&] { return m_file.get_dbl(id, dflt); });
	}
	str get_str(const std::string& id, const str& dflt) const override
	{
		m_reads.insert(id);
		return m_file.get_str(id, dflt);
	}
	unsigned get_uint(const std::string& id, unsigned dflt) const override
	{
		return parsed(id, [&] { return m_file.get_uint(id, dflt); });
	}
	bool get_bool(const std::string& id, bool dflt) const override
	{
		m_reads.insert(id);
		return m_file.get_bool(id, dflt);
	}
	void set_property(const std::string& id, const str& val) override
	{
		m_file.set_property(id, val);
	}
	const std::set<std::string>& reads() const { return m_reads; }
	const std::set<std::string>& file_keys() const { return m_file_keys; }

   private:
	template <typename F>
	auto parsed(const std::string& id, F get) const -> decltype(get())
	{
		m_reads.insert(id);
		try
		{
			return get();
		}
		catch (const std::logic_error&)  // std::invalid_argument, std::out_of_range
		{
			throw std::invalid_argument(
				"property " + id + "='" + m_file.get_str(id, "") + "' is not a number");
		}
	}
	FilePropertiesProvider m_file;
	std::set<std::string> m_file_keys;
	mutable std::set<std::string> m_reads;
};

struct ScanGeometry
{
	double angle_min, angle_increment, range_min, range_max;
};

using Ranges = py::array_t<float, py::array::c_style | py::array::forcecast>;

// LaserScanObserver::msg2scan of the original's ROS node: beams below range_min are dropped; a
// beam at or beyond range_max is a free (not occupied) point at range_max, dropped where
// in/lscan2D/skip_exceeding_vals is set. Not in the original: a NaN beam (no measurement) is
// dropped too (the original would insert it as an occupied point at NaN).
LaserScan2D makeScan(const Ranges& ranges, const ScanGeometry& g, bool skip_exceeding)
{
	const auto r = ranges.unchecked<1>();
	if (!(g.angle_increment != 0.0) || !std::isfinite(g.angle_increment))
		throw std::invalid_argument("angle_increment must be finite and non-zero");
	LaserScan2D scan;
	scan.points().reserve(static_cast<size_t>(r.shape(0)));
	double angle = g.angle_min - g.angle_increment;
	for (py::ssize_t i = 0; i < r.shape(0); i++)
	{
		double range = r(i);
		angle += g.angle_increment;
		if (std::isnan(range) || range < g.range_min) continue;
		bool occupied = true;
		if (g.range_max <= range)
		{
			if (skip_exceeding) continue;
			occupied = false;
			range = g.range_max;
		}
		scan.points().emplace_back(range, angle, occupied);
	}
	return scan;
}

RobotPose compose(const RobotPose& a, double x, double y, double th)
{
	return RobotPose(
		a.x + std::cos(a.theta) * x - std::sin(a.theta) * y,
		a.y + std::sin(a.theta) * x + std::cos(a.theta) * y, a.theta + th);
}

// The library's own reading of a converted scan: the world points its scan adder makes of it
// (GridMapScanAdder::append_scan: trig provider at the pose's heading, move_origin) with the
// laser at `laser_pose` and the base at the origin. For the conversion test.
py::array_t<double> scanPoints(
	const Ranges& ranges, double angle_min, double angle_increment, double range_min,
	double range_max, std::vector<double> laser_pose, bool skip_exceeding)
{
	if (laser_pose.size() != 3) throw std::invalid_argument("laser_pose must be [x, y, yaw]");
	auto scan = makeScan(ranges, {angle_min, angle_increment, range_min, range_max}, skip_exceeding);
	const RobotPose pose(laser_pose[0], laser_pose[1], laser_pose[2]);
	scan.trig_provider->set_base_angle(pose.theta);
	const auto& pts = scan.points();
	py::array_t<double> out({static_cast<py::ssize_t>(pts.size()), py::ssize_t{3}});
	auto o = out.mutable_unchecked<2>();
	for (size_t i = 0; i < pts.size(); i++)
	{
		const auto wp = pts[i].move_origin(pose.point(), scan.trig_provider);
		o(i, 0) = wp.x;
		o(i, 1) = wp.y;
		o(i, 2) = pts[i].is_occupied() ? 1.0 : 0.0;
	}
	return out;
}

class SingleHypothesisSlam
{
   public:
	SingleHypothesisSlam(const std::string& path, const Overrides& overrides)
		: m_props(path, overrides)
	{
		m_world = init_1h_slam(m_props);
		// what the original's ROS node reads besides the SLAM (src/ros/init_utils.h)
		m_skip_exceeding = m_props.get_bool("in/lscan2D/skip_exceeding_vals", false);
		m_trig_cache = m_props.get_bool("slam/performance/use_trig_cache", false);
	}

	// One scan with the base's odometry pose at its stamp (or none); returns the base pose in
	// the map frame. The original tracks the laser (its node looks up odom -> the scan's frame)
	// and adds the world-frame difference of consecutive odometry poses to its estimate.
	py::tuple process(
		const Ranges& ranges, double angle_min, double angle_increment, double range_min,
		double range_max, std::vector<double> laser_pose, std::optional<std::vector<double>> odom)
	{
		if (laser_pose.size() != 3) throw std::invalid_argument("laser_pose must be [x, y, yaw]");
		TransformedLaserScan tr;
		tr.quality = 1.0;
		tr.scan = makeScan(ranges, {angle_min, angle_increment, range_min, range_max}, m_skip_exceeding);
		if (m_trig_cache)
		{
			// as LaserScanObserver::trig_provider: angles from angle_min by angle_increment
			auto tp = std::make_shared<CachedTrigonometryProvider>();
			const double n = static_cast<double>(ranges.shape(0));
			tp->update(angle_min, angle_min + angle_increment * n, angle_increment);
			tr.scan.trig_provider = tp;
		}
		if (odom)
		{
			if (odom->size() != 3) throw std::invalid_argument("odom must be [x, y, yaw]");
			const RobotPose base((*odom)[0], (*odom)[1], (*odom)[2]);
			const RobotPose laser = compose(base, laser_pose[0], laser_pose[1], laser_pose[2]);
			tr.pose_delta = laser - m_prev_laser;  // the original's RobotPose::operator-
			m_prev_laser = laser;
		}
		m_world->handle_sensor_data(tr);
		const RobotPose& p = m_world->pose();  // the laser in the map frame
		// base = laser * inverse(laser_pose)
		const double th = p.theta - laser_pose[2];
		const double bx = p.x - (std::cos(th) * laser_pose[0] - std::sin(th) * laser_pose[1]);
		const double by = p.y - (std::sin(th) * laser_pose[0] + std::cos(th) * laser_pose[1]);
		return py::make_tuple(bx, by, std::atan2(std::sin(th), std::cos(th)));
	}

	// The map as the original's OccupancyGridPublisher writes it (every cell of the grid's
	// current extent, occupancy in percent: prob_occ * 100 truncated, origin at -scale * the
	// grid's origin cell), except that a cell no scan has updated (GridCell::is_unknown) is -1,
	// ROS's unknown, where the original writes the cell's prior.
	py::dict map() const
	{
		const GridMap& m = m_world->map();
		const int w = m.width(), h = m.height();
		const auto origin = m.origin();
		py::array_t<int8_t> data({static_cast<py::ssize_t>(h), static_cast<py::ssize_t>(w)});
		auto d = data.mutable_unchecked<2>();
		DiscretePoint2D pnt;
		for (int y = 0; y < h; y++)
			for (int x = 0; x < w; x++)
			{
				pnt.x = x - origin.x;
				pnt.y = y - origin.y;
				const GridCell& cell = m[pnt];
				d(y, x) = static_cast<int8_t>(
					cell.is_unknown() ? -1 : static_cast<int>(static_cast<double>(cell) * 100));
			}
		py::dict out;
		out["resolution"] = m.scale();
		out["origin_x"] = -m.scale() * origin.x;
		out["origin_y"] = -m.scale() * origin.y;
		out["data"] = data;
		return out;
	}

	std::vector<std::string> readKeys() const { return {m_props.reads().begin(), m_props.reads().end()}; }
	std::vector<std::string> fileKeys() const
	{
		return {m_props.file_keys().begin(), m_props.file_keys().end()};
	}

   private:
	RecordingProperties m_props;
	std::shared_ptr<SingleStateHypothesisLaserScanGridWorld> m_world;
	bool m_skip_exceeding = false, m_trig_cache = false;
	RobotPose m_prev_laser;
};

// Builds the SLAM once in a forked child (the original exits the process on a bad value):
// returns "" when it builds, else the last line the original printed to stderr (or the
// exception's message).
std::string checkConfig(const std::string& path, const Overrides& overrides)
{
	int fds[2];
	if (pipe(fds) != 0) throw std::runtime_error("pipe failed");
	std::fflush(nullptr);
	const pid_t pid = fork();
	if (pid < 0) throw std::runtime_error("fork failed");
	if (pid == 0)
	{
		close(fds[0]);
		const int devnull = open("/dev/null", O_WRONLY);
		dup2(devnull, STDOUT_FILENO);
		dup2(fds[1], STDERR_FILENO);
		int code = 0;
		try
		{
			SingleHypothesisSlam slam(path, overrides);
		}
		catch (const std::exception& e)
		{
			std::fprintf(stderr, "%s\n", e.what());
			code = 3;
		}
		std::fflush(nullptr);
		_exit(code);
	}
	close(fds[1]);
	std::string err;
	char buf[4096];
	ssize_t n;
	while ((n = read(fds[0], buf, sizeof buf)) > 0) err.append(buf, static_cast<size_t>(n));
	close(fds[0]);
	int status = 0;
	waitpid(pid, &status, 0);
	if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return "";
	while (!err.empty() && (err.back() == '\n' || err.back() == ' ')) err.pop_back();
	const auto nl = err.rfind('\n');
	std::string last = nl == std::string::npos ? err : err.substr(nl + 1);
	if (last.empty()) last = "it exited with status " + std::to_string(WEXITSTATUS(status));
	return last;
}

}  // namespace

PYBIND11_MODULE(slam_constructor_bridge, m)
{
	m.doc() = "OSLL slam-constructor's single-hypothesis SLAM (tinySLAM, vinySLAM), scan by scan.";
	m.def("scan_points", &scanPoints, py::arg("ranges"), py::arg("angle_min"),
		  py::arg("angle_increment"), py::arg("range_min"), py::arg("range_max"),
		  py::arg("laser_pose"), py::arg("skip_exceeding") = false);
	m.def("check_config", &checkConfig, py::arg("path"), py::arg("overrides"));
	py::class_<SingleHypothesisSlam>(m, "SingleHypothesisSlam")
		.def(py::init<const std::string&, const Overrides&>(), py::arg("path"),
			 py::arg("overrides"))
		.def("process", &SingleHypothesisSlam::process, py::arg("ranges"), py::arg("angle_min"),
			 py::arg("angle_increment"), py::arg("range_min"), py::arg("range_max"),
			 py::arg("laser_pose"), py::arg("odom"))
		.def("map", &SingleHypothesisSlam::map)
		.def("read_keys", &SingleHypothesisSlam::readKeys)
		.def("file_keys", &SingleHypothesisSlam::fileKeys);
}
