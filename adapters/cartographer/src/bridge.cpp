// cartographer_bridge: Google Cartographer's 2D SLAM (the library's MapBuilder: local
// trajectory builder with its pose extrapolator, motion filter and submaps, the pose graph with
// its background constraint search and optimisation) fed scan by scan, as a pybind11 extension.
// The SLAM is the library, built from its pinned source by build.sh. What the bridge adds is what
// the ROS glue (cartographer_ros: node_options.cc, trajectory_options.cc, node.cc,
// sensor_bridge.cc, msg_conversion.cc, occupancy_grid_node_main.cc) does around it:
//   - the options read from a Lua configuration file the way cartographer_node reads them (every
//     key it reads, so the library's own check that every key is read exactly once applies);
//   - the expected sensors ("scan", and "odom" with use_odometry), the sampling ratios;
//   - a LaserScan as LaserScanToPointCloudWithIntensities converts it (ranges within
//     [range_min, range_max], float angles, point times from time_increment, the cloud's time its
//     last point's), cut into num_subdivisions_per_laser_scan pieces as SensorBridge does, moved
//     into the tracking frame (the base: the laser's pose on it);
//   - odometry as the base's pose in the odom frame;
//   - the pose per scan: the local SLAM result for it (map <- local from the pose graph, times the
//     local pose), as cartographer_node publishes it; for a scan the library gives no result
//     for (accumulating, dropped, sampled out), the node's own PoseExtrapolator at the scan's time;
//   - the map as occupancy_grid_node paints it (the library's submap painter over every submap at
//     its global pose), values and origin as CreateOccupancyGridMsg sets them;
//   - at the end FinishTrajectory and RunFinalOptimization (cartographer_node's shutdown), and
//     every scan carried by its node's optimised pose as the final trajectory.
// A configuration problem is a glog FATAL in the library (which aborts the process):
// `check_configuration` reads the configuration and builds the SLAM once in a forked child and
// returns the FATAL message, so the node reports it as one line.
#include <cairo/cairo.h>
#include <fcntl.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <map>
#include <memory>
#include <regex>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "cartographer/common/configuration_file_resolver.h"
#include "cartographer/common/fixed_ratio_sampler.h"
#include "cartographer/common/lua_parameter_dictionary.h"
#include "cartographer/common/time.h"
#include "cartographer/io/submap_painter.h"
#include "cartographer/mapping/map_builder.h"
#include "cartographer/mapping/map_builder_interface.h"
#include "cartographer/mapping/pose_extrapolator.h"
#include "cartographer/mapping/value_conversion_tables.h"
#include "cartographer/sensor/odometry_data.h"
#include "cartographer/sensor/point_cloud.h"
#include "cartographer/sensor/timed_point_cloud_data.h"
#include "cartographer/transform/rigid_transform.h"
#include "cartographer/transform/transform.h"
#include "glog/logging.h"

namespace py = pybind11;
namespace carto = cartographer;
using carto::common::Time;
using carto::transform::Rigid3d;

namespace
{
constexpr char kScan[] = "scan";  // cartographer_node's sensor ids: its topic names
constexpr char kOdom[] = "odom";
constexpr double kExtrapolationEstimationTimeSec = 0.001;  // cartographer_node's (node.cc)

// What cartographer_node reads of its configuration (NodeOptions and TrajectoryOptions).
struct Options
{
	carto::mapping::proto::MapBuilderOptions map_builder;
	carto::mapping::proto::TrajectoryBuilderOptions trajectory_builder;
	bool use_pose_extrapolator = true;
	bool use_odometry = false;
	int num_subdivisions_per_laser_scan = 1;
	double rangefinder_sampling_ratio = 1.0, odometry_sampling_ratio = 1.0;
};

// The configuration: the file `basename` found in `directories` (the resolver's search order),
// its chunk run as a function so that `overrides` (Lua statements on `options` and the globals
// the included files define) apply before it is read.
std::string configurationCode(
	const std::string& basename, const std::vector<std::string>& directories,
	const std::string& overrides)
{
	carto::common::ConfigurationFileResolver resolver(directories);
	const std::string content = resolver.GetFileContentOrDie(basename);
	return "local options = (function()\n" + content + "\nend)()\n" + overrides +
		   "\nreturn options\n";
}

// Every key cartographer_node reads, in its order (CreateNodeOptions, CreateTrajectoryOptions);
// the ones the contract has no use for are read and left unused, so the library's check that
// every key is used exactly once holds as there. What the contract cannot feed is an error.
Options readOptions(
	const std::string& basename, const std::vector<std::string>& directories,
	const std::string& overrides)
{
	auto code = configurationCode(basename, directories, overrides);
	carto::common::LuaParameterDictionary d(
		code, std::make_unique<carto::common::ConfigurationFileResolver>(directories));
	Options o;
	o.map_builder = carto::mapping::CreateMapBuilderOptions(d.GetDictionary("map_builder").get());
	d.GetString("map_frame");
	d.GetDouble("lookup_transform_timeout_sec");
	d.GetDouble("submap_publish_period_sec");
	d.GetDouble("pose_publish_period_sec");
	d.GetDouble("trajectory_publish_period_sec");
	if (d.HasKey("publish_to_tf")) d.GetBool("publish_to_tf");
	if (d.HasKey("publish_tracked_pose")) d.GetBool("publish_tracked_pose");
	if (d.HasKey("use_pose_extrapolator")) o.use_pose_extrapolator = d.GetBool("use_pose_extrapolator");
	o.trajectory_builder =
		carto::mapping::CreateTrajectoryBuilderOptions(d.GetDictionary("trajectory_builder").get());
	d.GetString("tracking_frame");
	d.GetString("published_frame");
	d.GetString("odom_frame");
	d.GetBool("provide_odom_frame");
	o.use_odometry = d.GetBool("use_odometry");
	const bool nav_sat = d.GetBool("use_nav_sat");
	const bool landmarks = d.GetBool("use_landmarks");
	d.GetBool("publish_frame_projected_to_2d");
	const int laser_scans = d.GetNonNegativeInt("num_laser_scans");
	const int multi_echo = d.GetNonNegativeInt("num_multi_echo_laser_scans");
	o.num_subdivisions_per_laser_scan = d.GetNonNegativeInt("num_subdivisions_per_laser_scan");
	const int point_clouds = d.GetNonNegativeInt("num_point_clouds");
	o.rangefinder_sampling_ratio = d.GetDouble("rangefinder_sampling_ratio");
	o.odometry_sampling_ratio = d.GetDouble("odometry_sampling_ratio");
	d.GetDouble("fixed_frame_pose_sampling_ratio");
	d.GetDouble("imu_sampling_ratio");
	d.GetDouble("landmarks_sampling_ratio");
	// cartographer_node's CheckTrajectoryOptions
	CHECK_GE(o.num_subdivisions_per_laser_scan, 1);
	CHECK_GE(laser_scans + multi_echo + point_clouds, 1)
		<< "Configuration error: 'num_laser_scans', 'num_multi_echo_laser_scans' and "
		   "'num_point_clouds' are all zero, but at least one is required.";
	// what slam_bench's contract (one LaserScan topic, odometry, nothing else) can feed
	CHECK(laser_scans + multi_echo == 1 && point_clouds == 0)
		<< "slam_bench feeds one laser scan topic: num_laser_scans + num_multi_echo_laser_scans "
		   "must be 1 and num_point_clouds 0";
	CHECK(!nav_sat && !landmarks) << "slam_bench has no NavSatFix or landmarks: use_nav_sat and "
									 "use_landmarks must be false";
	CHECK(o.map_builder.use_trajectory_builder_2d() && !o.map_builder.use_trajectory_builder_3d())
		<< "this adapter runs Cartographer 2D: MAP_BUILDER.use_trajectory_builder_2d must be true "
		   "and use_trajectory_builder_3d false";
	CHECK(!o.trajectory_builder.trajectory_builder_2d_options().use_imu_data())
		<< "slam_bench has no IMU: TRAJECTORY_BUILDER_2D.use_imu_data must be false";
	CHECK(o.rangefinder_sampling_ratio > 0 && o.rangefinder_sampling_ratio <= 1 &&
		  o.odometry_sampling_ratio > 0 && o.odometry_sampling_ratio <= 1)
		<< "the sampling ratios must be in (0, 1]";
	return o;
}

// cartographer_ros's FromRos: universal time in 100 ns ticks.
Time fromRos(int64_t sec, uint32_t nsec)
{
	return carto::common::FromUniversal(
		(sec + carto::common::kUtsEpochOffsetFromUnixEpochInSeconds) * 10000000LL +
		(static_cast<int64_t>(nsec) + 50) / 100);
}

Rigid3d planar(double x, double y, double yaw)
{
	return Rigid3d(Eigen::Vector3d(x, y, 0.0), Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
}

py::tuple pose2d(const Rigid3d& p)
{
	const auto q = carto::transform::Project2D(p);
	return py::make_tuple(q.translation().x(), q.translation().y(), q.rotation().angle());
}

using Ranges = py::array_t<float, py::array::c_style | py::array::forcecast>;

// LaserScanToPointCloudWithIntensities (single echo): the points in the laser frame, each with
// its time relative to the cloud's last point; returns the cloud's time offset from the stamp.
float laserScanToPoints(
	const Ranges& ranges, float angle_min, float angle_increment, float time_increment,
	float range_min, float range_max, carto::sensor::TimedPointCloud& points)
{
	const auto r = ranges.unchecked<1>();
	points.clear();
	float angle = angle_min;
	for (py::ssize_t i = 0; i < r.shape(0); ++i)
	{
		const float range = r(i);
		if (range_min <= range && range <= range_max)
		{
			const Eigen::AngleAxisf rotation(angle, Eigen::Vector3f::UnitZ());
			points.push_back(carto::sensor::TimedRangefinderPoint{
				rotation * (range * Eigen::Vector3f::UnitX()),
				static_cast<float>(i) * time_increment});
		}
		angle += angle_increment;
	}
	if (points.empty()) return 0.0f;
	const float duration = points.back().time;
	for (auto& p : points) p.time -= duration;
	return duration;
}

struct ScanRecord
{
	Time time;
	int64_t sec;
	uint32_t nsec;
	bool resolved = false;
	bool from_library = false;  // the local SLAM's result (else the node's extrapolator)
	Rigid3d local;
};

class Cartographer
{
   public:
	Cartographer(
		const std::string& basename, const std::vector<std::string>& directories,
		const std::string& overrides, std::vector<double> laser_pose)
		: m_options(readOptions(basename, directories, overrides)),
		  m_range_sampler(m_options.rangefinder_sampling_ratio),
		  m_odom_sampler(m_options.odometry_sampling_ratio)
	{
		if (laser_pose.size() != 3) throw std::invalid_argument("laser_pose must be [x, y, yaw]");
		m_laser = planar(laser_pose[0], laser_pose[1], laser_pose[2]);
		m_builder = carto::mapping::CreateMapBuilder(m_options.map_builder);
		std::set<carto::mapping::TrajectoryBuilderInterface::SensorId> sensors;
		using SensorType = carto::mapping::TrajectoryBuilderInterface::SensorId::SensorType;
		sensors.insert({SensorType::RANGE, kScan});
		if (m_options.use_odometry) sensors.insert({SensorType::ODOMETRY, kOdom});
		m_trajectory = m_builder->AddTrajectoryBuilder(
			sensors, m_options.trajectory_builder,
			[this](
				int, Time time, Rigid3d local_pose, carto::sensor::RangeData range_data,
				std::unique_ptr<const carto::mapping::TrajectoryBuilderInterface::InsertionResult>)
			{ onLocalResult(time, local_pose, std::move(range_data)); });
		m_trajectory_builder = m_builder->GetTrajectoryBuilder(m_trajectory);
		m_extrapolator = std::make_unique<carto::mapping::PoseExtrapolator>(
			carto::common::FromSeconds(kExtrapolationEstimationTimeSec),
			m_options.trajectory_builder.trajectory_builder_2d_options().imu_gravity_time_constant());
	}

	// cartographer_node's shutdown finishes every trajectory (the collator requires it).
	~Cartographer()
	{
		if (!m_finished) m_builder->FinishTrajectory(m_trajectory);
	}

	bool useOdometry() const { return m_options.use_odometry; }

	// One odometry message (the base's pose in the odom frame). Returns the poses of the scans it
	// resolved: [(sec, nsec, x, y, yaw)].
	py::list addOdometry(int64_t sec, uint32_t nsec, double x, double y, double yaw)
	{
		if (m_finished || !m_options.use_odometry) return py::list();
		if (!m_odom_sampler.Pulse()) return py::list();
		const carto::sensor::OdometryData data{fromRos(sec, nsec), planar(x, y, yaw)};
		if (m_options.use_pose_extrapolator) m_extrapolator->AddOdometryData(data);
		m_trajectory_builder->AddSensorData(kOdom, data);
		return takeResolved();
	}

	// One LaserScan. Returns the poses of the scans resolved (this one, when the library
	// processed it at once).
	py::list addScan(
		const Ranges& ranges, float angle_min, float angle_increment, float time_increment,
		float range_min, float range_max, int64_t sec, uint32_t nsec)
	{
		if (m_finished) return py::list();
		carto::sensor::TimedPointCloud points;
		const float duration = laserScanToPoints(
			ranges, angle_min, angle_increment, time_increment, range_min, range_max, points);
		const Time time = fromRos(sec, nsec) + carto::common::FromSeconds(duration);
		m_scans.push_back(ScanRecord{time, sec, nsec});
		++m_scans_received;
		// Node::HandleLaserScanMessage's sampler; SensorBridge drops a scan without points and
		// the subdivisions not after the previous one (a log whose stamps go back)
		const size_t i = m_scans.size() - 1;
		m_pending.push_back(i);  // resolved by its result (which may come at once), else extrapolated
		if (!(m_range_sampler.Pulse() && !points.empty() && handleLaserScan(time, points)))
		{
			// the library never sees it: the node's pose now
			const auto it = std::find(m_pending.begin(), m_pending.end(), i);
			if (it != m_pending.end()) m_pending.erase(it);
			if (!m_scans[i].resolved) resolveNow(i);
		}
		return takeResolved();
	}

	// cartographer_node's shutdown, first half: FinishTrajectory (the collator hands over what it
	// held). Returns the poses of the scans resolved then.
	py::list finish()
	{
		if (m_finished) return py::list();
		m_finished = true;
		{
			py::gil_scoped_release release;
			m_builder->FinishTrajectory(m_trajectory);
		}
		resolveUpTo(Time::max());
		return takeResolved();
	}

	// The second half: RunFinalOptimization (it first waits for the pose graph's queued work:
	// constraint searches a loaded machine has not caught up with).
	void runFinalOptimization()
	{
		py::gil_scoped_release release;
		m_builder->pose_graph()->RunFinalOptimization();
	}

	// Every scan in the map frame (after run_final_optimization: the final trajectory): the scan's
	// local pose carried by the optimised pose of the newest trajectory node at or before it (the
	// first node for scans before it). [(sec, nsec, x, y, yaw)]
	py::list finalTrajectory() const
	{
		py::list out;
		const auto nodes = m_builder->pose_graph()->GetTrajectoryNodePoses();
		std::vector<std::pair<Time, Rigid3d>> correction;  // node time -> global * local^-1
		for (const auto& id_node : nodes)
		{
			if (id_node.id.trajectory_id != m_trajectory) continue;
			const auto& n = id_node.data;
			if (!n.constant_pose_data.has_value()) continue;
			correction.emplace_back(
				n.constant_pose_data->time, n.global_pose * n.constant_pose_data->local_pose.inverse());
		}
		if (correction.empty()) return out;
		size_t k = 0;
		for (const auto& s : m_scans)
		{
			if (!s.resolved) continue;
			while (k + 1 < correction.size() && correction[k + 1].first <= s.time) ++k;
			const Rigid3d g = correction[k].second * s.local;
			py::tuple p = pose2d(g);
			out.append(py::make_tuple(s.sec, s.nsec, p[0], p[1], p[2]));
		}
		return out;
	}

	// occupancy_grid_node: every submap painted at its global pose at `resolution`; free 0 ..
	// occupied 100 from the painted intensity, -1 where nothing was observed; rows from the
	// bottom; None before the first submap.
	py::object map(double resolution)
	{
		const auto submaps = m_builder->pose_graph()->GetAllSubmapData();
		std::map<carto::mapping::SubmapId, carto::io::SubmapSlice> slices;
		for (const auto& id_data : submaps)
		{
			if (id_data.id.trajectory_id != m_trajectory || !id_data.data.submap) continue;
			const auto proto = id_data.data.submap->ToProto(/*include_grid_data=*/true);
			carto::io::FillSubmapSlice(
				id_data.data.pose, proto, &slices[id_data.id], &m_conversion_tables);
		}
		if (slices.empty()) return py::none();
		auto painted = carto::io::PaintSubmapSlices(slices, resolution);
		cairo_surface_t* surface = painted.surface.get();
		cairo_surface_flush(surface);
		const int width = cairo_image_surface_get_width(surface);
		const int height = cairo_image_surface_get_height(surface);
		const int stride = cairo_image_surface_get_stride(surface);
		const unsigned char* bytes = cairo_image_surface_get_data(surface);
		py::array_t<int8_t> data({static_cast<py::ssize_t>(height), static_cast<py::ssize_t>(width)});
		auto d = data.mutable_unchecked<2>();
		for (int y = height - 1, row = 0; y >= 0; --y, ++row)
		{
			const uint32_t* line = reinterpret_cast<const uint32_t*>(bytes + y * stride);
			for (int x = 0; x < width; ++x)
			{
				const uint32_t packed = line[x];
				const unsigned char color = packed >> 16;
				const unsigned char observed = packed >> 8;
				d(row, x) = observed == 0
								? int8_t(-1)
								: static_cast<int8_t>(carto::common::RoundToInt((1. - color / 255.) * 100.));
			}
		}
		py::dict out;
		out["resolution"] = resolution;
		out["origin_x"] = -painted.origin.x() * resolution;
		out["origin_y"] = (-height + painted.origin.y()) * resolution;
		out["data"] = data;
		return out;
	}

	// The returns and misses of the newest local SLAM result, in the local frame (what the
	// library made of the scan after its own range filter and voxel filter).
	py::tuple lastRangeData() const
	{
		auto arr = [](const carto::sensor::PointCloud& pc)
		{
			py::array_t<double> a({static_cast<py::ssize_t>(pc.size()), py::ssize_t{2}});
			auto m = a.mutable_unchecked<2>();
			for (size_t i = 0; i < pc.size(); ++i)
				m(i, 0) = pc[i].position.x(), m(i, 1) = pc[i].position.y();
			return a;
		};
		return py::make_tuple(arr(m_last_range.returns), arr(m_last_range.misses));
	}

	py::dict stats() const
	{
		int library = 0, extrapolated = 0;
		for (const auto& s : m_scans)
			if (s.resolved) (s.from_library ? library : extrapolated)++;
		py::dict out;
		out["scans"] = m_scans_received;
		out["local_results"] = library;
		out["extrapolated"] = extrapolated;
		out["nodes"] = static_cast<int>(m_builder->pose_graph()->GetTrajectoryNodePoses().size());
		out["submaps"] = static_cast<int>(m_builder->pose_graph()->GetAllSubmapPoses().size());
		return out;
	}

   private:
	// SensorBridge::HandleLaserScan and HandleRangefinder: the cloud cut into subdivisions, each
	// timed by its last point, one not after the previous one dropped, moved into the tracking
	// frame.
	// Returns whether any subdivision went to the library.
	bool handleLaserScan(Time time, const carto::sensor::TimedPointCloud& points)
	{
		bool added = false;
		const int n = m_options.num_subdivisions_per_laser_scan;
		for (int i = 0; i != n; ++i)
		{
			const size_t start = points.size() * i / n, end = points.size() * (i + 1) / n;
			if (start == end) continue;
			carto::sensor::TimedPointCloud sub(points.begin() + start, points.begin() + end);
			const float to_end = sub.back().time;
			const Time sub_time = time + carto::common::FromSeconds(to_end);
			if (m_have_previous_subdivision && m_previous_subdivision >= sub_time)
			{
				LOG(WARNING) << "Ignored subdivision of a LaserScan message because previous "
								"subdivision time "
							 << m_previous_subdivision << " is not before current subdivision time "
							 << sub_time;
				continue;
			}
			m_previous_subdivision = sub_time, m_have_previous_subdivision = true;
			for (auto& p : sub) p.time -= to_end;
			m_trajectory_builder->AddSensorData(
				kScan, carto::sensor::TimedPointCloudData{
						   sub_time, m_laser.translation().cast<float>(),
						   carto::sensor::TransformTimedPointCloud(sub, m_laser.cast<float>())});
			added = true;
		}
		return added;
	}

	void onLocalResult(Time time, const Rigid3d& local_pose, carto::sensor::RangeData range_data)
	{
		// Scans before this result that got none: the node's extrapolator at their time (before
		// it learns this pose, as cartographer_node would have published them).
		resolveUpTo(time);
		if (!m_pending.empty())
		{
			ScanRecord& s = m_scans[m_pending.front()];
			if (s.time == time)
			{
				s.local = local_pose, s.resolved = true, s.from_library = true;
				m_resolved.push_back(m_pending.front());
				m_pending.pop_front();
			}
		}
		m_extrapolator->AddPose(time, local_pose);
		m_have_pose = true;
		m_last_local = local_pose;
		m_last_range = std::move(range_data);
	}

	// Resolves the pending scans stamped before `limit` with the node's extrapolator.
	void resolveUpTo(Time limit)
	{
		while (!m_pending.empty() && m_scans[m_pending.front()].time < limit)
		{
			resolveNow(m_pending.front());
			m_pending.pop_front();
		}
	}

	// A scan without a local SLAM result: the node's extrapolator at its stamp (the newest local
	// pose for a stamp before it, the trajectory's start before any).
	void resolveNow(size_t i)
	{
		ScanRecord& s = m_scans[i];
		if (!m_have_pose) s.local = Rigid3d::Identity();
		else if (m_options.use_pose_extrapolator && s.time >= m_extrapolator->GetLastPoseTime() &&
				 s.time >= m_extrapolator->GetLastExtrapolatedTime())  // its trackers only advance
			s.local = m_extrapolator->ExtrapolatePose(s.time);
		else s.local = m_last_local;
		s.resolved = true;
		m_resolved.push_back(i);
	}

	py::list takeResolved()
	{
		py::list out;
		if (m_resolved.empty()) return out;
		const Rigid3d local_to_map = m_builder->pose_graph()->GetLocalToGlobalTransform(m_trajectory);
		for (size_t i : m_resolved)
		{
			const ScanRecord& s = m_scans[i];
			py::tuple p = pose2d(local_to_map * s.local);
			out.append(py::make_tuple(s.sec, s.nsec, p[0], p[1], p[2]));
		}
		m_resolved.clear();
		return out;
	}

	Options m_options;
	carto::common::FixedRatioSampler m_range_sampler, m_odom_sampler;
	Rigid3d m_laser;
	std::unique_ptr<carto::mapping::MapBuilderInterface> m_builder;
	int m_trajectory = 0;
	carto::mapping::TrajectoryBuilderInterface* m_trajectory_builder = nullptr;
	std::unique_ptr<carto::mapping::PoseExtrapolator> m_extrapolator;
	carto::mapping::ValueConversionTables m_conversion_tables;
	std::vector<ScanRecord> m_scans;
	std::deque<size_t> m_pending;
	std::vector<size_t> m_resolved;
	bool m_finished = false, m_have_pose = false, m_have_previous_subdivision = false;
	Time m_previous_subdivision;
	Rigid3d m_last_local;
	carto::sensor::RangeData m_last_range;
	int m_scans_received = 0;
};

// The library's FATAL message from the stderr of a child that died of it: the first line of
// the text after glog's prefix ("F1224 14:30:00.123456 1234 file.cc:83] ").
std::string fatalMessage(const std::string& err)
{
	static const std::regex line(R"(^F\d{4,8} [0-9:.]+ +\d+ [^\]]+\] (.*)$)");
	size_t start = 0;
	while (start < err.size())
	{
		size_t end = err.find('\n', start);
		if (end == std::string::npos) end = err.size();
		const std::string l = err.substr(start, end - start);
		std::smatch m;
		if (std::regex_match(l, m, line)) return m[1];
		start = end + 1;
	}
	return "";
}

// Reads the configuration and builds the SLAM once in a forked child (the library aborts the
// process on a bad configuration): "" when it builds, else the library's message.
std::string checkConfiguration(
	const std::string& basename, const std::vector<std::string>& directories,
	const std::string& overrides)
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
		FLAGS_minloglevel = google::GLOG_FATAL;
		int code = 0;
		try
		{
			Cartographer slam(basename, directories, overrides, {0.0, 0.0, 0.0});
		}
		catch (const std::exception& e)
		{
			std::fprintf(stderr, "F0000 00:00:00.000000 0 bridge.cpp:0] %s\n", e.what());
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
	std::string msg = fatalMessage(err);
	if (msg.empty())
		msg = "the configuration did not load (" +
			  (WIFSIGNALED(status) ? "signal " + std::to_string(WTERMSIG(status))
								   : "status " + std::to_string(WEXITSTATUS(status))) +
			  ")";
	return msg;
}

// A glog FATAL prints its message, then aborts without the stack dump (so that the message is the
// last line of the node's stderr, which slam_bench quotes).
[[noreturn]] void abortQuietly()
{
	std::fflush(nullptr);
	std::abort();
}

}  // namespace

PYBIND11_MODULE(cartographer_bridge, m)
{
	m.doc() = "Google Cartographer's 2D SLAM run as cartographer_node runs it, scan by scan.";
	if (!google::IsGoogleLoggingInitialized())
	{
		FLAGS_logtostderr = true;
		google::InitGoogleLogging("cartographer");
		google::InstallFailureFunction(&abortQuietly);
	}
	m.def("check_configuration", &checkConfiguration, py::arg("basename"), py::arg("directories"),
		  py::arg("overrides"));
	m.def("configuration_code", &configurationCode, py::arg("basename"), py::arg("directories"),
		  py::arg("overrides"));
	py::class_<Cartographer>(m, "Cartographer")
		.def(py::init<const std::string&, const std::vector<std::string>&, const std::string&,
					  std::vector<double>>(),
			 py::arg("basename"), py::arg("directories"), py::arg("overrides"),
			 py::arg("laser_pose"))
		.def_property_readonly("use_odometry", &Cartographer::useOdometry)
		.def("add_odometry", &Cartographer::addOdometry, py::arg("sec"), py::arg("nsec"),
			 py::arg("x"), py::arg("y"), py::arg("yaw"))
		.def("add_scan", &Cartographer::addScan, py::arg("ranges"), py::arg("angle_min"),
			 py::arg("angle_increment"), py::arg("time_increment"), py::arg("range_min"),
			 py::arg("range_max"), py::arg("sec"), py::arg("nsec"))
		.def("finish", &Cartographer::finish)
		.def("run_final_optimization", &Cartographer::runFinalOptimization)
		.def("final_trajectory", &Cartographer::finalTrajectory)
		.def("map", &Cartographer::map, py::arg("resolution"))
		.def("last_range_data", &Cartographer::lastRangeData)
		.def("stats", &Cartographer::stats);
}
