// mrpt_bridge: the few MRPT calls the ROS 2 node needs, as a pybind11 extension.
//
// One class per MRPT SLAM (ICP-SLAM, RBPF grid mapping, graph SLAM) behind one interface:
// construct it from INI text (MRPT's own sample plus the node's overrides), feed it one scan
// with the odometry at that scan's stamp, read back the pose and the occupancy grid. Scans are
// converted to mrpt::obs::CObservation2DRangeScan here and nowhere else, and
// `scan_points` exposes MRPT's own reading of such a scan so the conversion can be tested
// against it. Every MRPT error surfaces as a Python exception carrying MRPT's message.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <mrpt/config/CConfigFileMemory.h>
#include <mrpt/graphs/CNetworkOfPoses.h>
#include <mrpt/graphslam/CGraphSlamEngine.h>
#include <mrpt/graphslam/ERD/CICPCriteriaERD.h>
#include <mrpt/graphslam/ERD/CLoopCloserERD.h>
#include <mrpt/graphslam/GSO/CLevMarqGSO.h>
#include <mrpt/graphslam/NRD/CFixedIntervalsNRD.h>
#include <mrpt/graphslam/NRD/CICPCriteriaNRD.h>
#include <mrpt/maps/CMultiMetricMap.h>
#include <mrpt/maps/COccupancyGridMap2D.h>
#include <mrpt/maps/CSimpleMap.h>
#include <mrpt/maps/CSimplePointsMap.h>
#include <mrpt/obs/CActionCollection.h>
#include <mrpt/obs/CActionRobotMovement2D.h>
#include <mrpt/obs/CObservation2DRangeScan.h>
#include <mrpt/obs/CSensoryFrame.h>
#include <mrpt/poses/CPose2D.h>
#include <mrpt/poses/CPose3D.h>
#include <mrpt/random/RandomGenerators.h>
#include <mrpt/slam/CMetricMapBuilderICP.h>
#include <mrpt/slam/CMetricMapBuilderRBPF.h>
#include <mrpt/system/datetime.h>
#include <mrpt/version.h>

#include <cmath>
#include <fstream>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace py = pybind11;
using mrpt::poses::CPose2D;
using mrpt::poses::CPose3D;

namespace
{
using Key = std::pair<std::string, std::string>;

// An in-memory INI that remembers every (section, key) MRPT asked for, so an override naming a
// key MRPT never reads is an error instead of being silently ignored (MRPT falls back to its
// defaults for missing keys and never complains about extra ones).
class RecordingConfig : public mrpt::config::CConfigFileMemory
{
   public:
	explicit RecordingConfig(const std::string& text)
		: mrpt::config::CConfigFileMemory(text)
	{
	}
	std::set<Key>& reads() const { return m_reads; }

   protected:
	std::string readString(
		const std::string& section, const std::string& name,
		const std::string& defaultStr,
		bool failIfNotFound = false) const override
	{
		m_reads.emplace(section, name);
		return mrpt::config::CConfigFileMemory::readString(
			section, name, defaultStr, failIfNotFound);
	}

   private:
	mutable std::set<Key> m_reads;
};

struct ScanGeometry
{
	double angle_min, angle_increment, range_min, range_max;
	double lx, ly, lyaw;  // the laser on the base
};

// ROS LaserScan -> MRPT: MRPT's beams are symmetric about the sensor's x axis
// (angle_i = -aperture/2 + i * aperture/(N-1), mirrored when !rightToLeft), a ROS scan need not
// be: the middle angle goes into the sensor pose's yaw. Beams that are not finite, below
// range_min or at/beyond range_max are invalid (MRPT's "no return"; grid insertion treats them
// as free space up to maxRange where considerInvalidRangesAsFreeSpace is set).
mrpt::obs::CObservation2DRangeScan::Ptr makeScan(
	const py::array_t<float, py::array::c_style | py::array::forcecast>& ranges,
	const ScanGeometry& g, double stamp)
{
	const auto r = ranges.unchecked<1>();
	const size_t n = static_cast<size_t>(r.shape(0));
	if (n < 2) throw std::invalid_argument("a scan needs at least 2 beams");
	if (!(g.angle_increment != 0.0) || !std::isfinite(g.angle_increment))
		throw std::invalid_argument("angle_increment must be finite and non-zero");
	auto obs = std::make_shared<mrpt::obs::CObservation2DRangeScan>();
	obs->sensorLabel = "LASER";
	obs->timestamp = mrpt::Clock::fromDouble(stamp);
	obs->aperture = static_cast<float>(std::abs(g.angle_increment) * (n - 1));
	obs->rightToLeft = g.angle_increment > 0;
	obs->maxRange = static_cast<float>(g.range_max);
	const double mid = g.angle_min + 0.5 * g.angle_increment * (n - 1);
	obs->sensorPose = CPose3D(g.lx, g.ly, 0.0, g.lyaw + mid, 0.0, 0.0);
	obs->resizeScan(n);
	for (size_t i = 0; i < n; i++)
	{
		const float v = r(i);
		const bool valid = std::isfinite(v) && v >= g.range_min && v < g.range_max && v > 0;
		obs->setScanRange(i, valid ? v : static_cast<float>(g.range_max));
		obs->setScanRangeValidity(i, valid);
	}
	return obs;
}

// MRPT's own interpretation of a scan: the points CSimplePointsMap makes of it with the robot at
// the origin (base frame), no decimation. For the conversion test.
py::array_t<double> scanPoints(
	const py::array_t<float, py::array::c_style | py::array::forcecast>& ranges,
	double angle_min, double angle_increment, double range_min, double range_max,
	std::vector<double> laser_pose)
{
	if (laser_pose.size() != 3) throw std::invalid_argument("laser_pose must be [x, y, yaw]");
	const ScanGeometry g{angle_min,	   angle_increment, range_min,	  range_max,
						 laser_pose[0], laser_pose[1],	   laser_pose[2]};
	auto obs = makeScan(ranges, g, 0.0);
	mrpt::maps::CSimplePointsMap pts;
	pts.insertionOptions.minDistBetweenLaserPoints = 0;
	pts.insertionOptions.also_interpolate = false;
	pts.insertObservation(*obs, CPose3D());
	std::vector<float> xs, ys;
	pts.getAllPoints(xs, ys);
	py::array_t<double> out({static_cast<py::ssize_t>(xs.size()), py::ssize_t{2}});
	auto o = out.mutable_unchecked<2>();
	for (size_t i = 0; i < xs.size(); i++)
	{
		o(i, 0) = xs[i];
		o(i, 1) = ys[i];
	}
	return out;
}

// COccupancyGridMap2D -> the fields of a nav_msgs/OccupancyGrid. MRPT stores the probability of
// a cell being free (getCell: 1 = free); ROS wants occupancy in percent, -1 where never observed
// (MRPT's raw log-odds 0).
py::dict gridToDict(const mrpt::maps::COccupancyGridMap2D& grid)
{
	const int w = static_cast<int>(grid.getSizeX()), h = static_cast<int>(grid.getSizeY());
	py::array_t<int8_t> data({static_cast<py::ssize_t>(h), static_cast<py::ssize_t>(w)});
	auto d = data.mutable_unchecked<2>();
	const auto& raw = grid.getRawMap();
	for (int y = 0; y < h; y++)
		for (int x = 0; x < w; x++)
		{
			const auto c = raw[static_cast<size_t>(x) + static_cast<size_t>(y) * w];
			d(y, x) = c == 0 ? int8_t(-1)
							 : static_cast<int8_t>(std::lround(
								   100.0 * (1.0 - mrpt::maps::COccupancyGridMap2D::l2p(c))));
		}
	py::dict out;
	out["resolution"] = grid.getResolution();
	out["origin_x"] = grid.getXMin();
	out["origin_y"] = grid.getYMin();
	out["data"] = data;
	return out;
}

mrpt::obs::CActionRobotMovement2D::TMotionModelOptions motionModel(const RecordingConfig& cfg)
{
	// The odometry noise model MRPT attaches to every odometry increment
	// (CActionRobotMovement2D::TMotionModelOptions, Gaussian model). MRPT's apps take it from
	// the rawlog; here it comes from the adapter's own section, MRPT's defaults where unset.
	mrpt::obs::CActionRobotMovement2D::TMotionModelOptions m;
	auto& g = m.gaussianModel;
	const std::string s = "adapter_motion_model";
	g.a1 = cfg.read_double(s, "a1", g.a1);
	g.a2 = cfg.read_double(s, "a2", g.a2);
	g.a3 = cfg.read_double(s, "a3", g.a3);
	g.a4 = cfg.read_double(s, "a4", g.a4);
	g.minStdXY = cfg.read_double(s, "minStdXY", g.minStdXY);
	g.minStdPHI = mrpt::DEG2RAD(cfg.read_double(s, "minStdPHI_deg", mrpt::RAD2DEG(g.minStdPHI)));
	return m;
}

class Slam
{
   public:
	Slam(const std::string& ini_text) : m_cfg(ini_text), m_motion(motionModel(m_cfg)) {}
	virtual ~Slam() = default;

	// One scan with the odometry at its stamp (or none): returns the base pose in the map frame.
	py::tuple process(
		double stamp,
		const py::array_t<float, py::array::c_style | py::array::forcecast>& ranges,
		double angle_min, double angle_increment, double range_min, double range_max,
		std::vector<double> laser_pose, std::optional<std::vector<double>> odom)
	{
		if (laser_pose.size() != 3) throw std::invalid_argument("laser_pose must be [x, y, yaw]");
		const ScanGeometry g{angle_min,	   angle_increment, range_min,	  range_max,
							 laser_pose[0], laser_pose[1],	   laser_pose[2]};
		// MRPT's pose estimators extrapolate by time: keep its clock strictly increasing even
		// where a log's stamps repeat or go back (the pose is still stamped with the scan's
		// own stamp by the node).
		const double t = m_last_t ? std::max(stamp, *m_last_t + 1e-6) : stamp;
		m_last_t = t;
		auto obs = makeScan(ranges, g, t);
		CPose2D inc(0, 0, 0);
		if (odom)
		{
			if (odom->size() != 3) throw std::invalid_argument("odom must be [x, y, yaw]");
			const CPose2D now((*odom)[0], (*odom)[1], (*odom)[2]);
			if (m_last_odom) inc = now - *m_last_odom;
			m_last_odom = now;
		}
		auto act = std::make_shared<mrpt::obs::CActionRobotMovement2D>();
		act->computeFromOdometry(inc, m_motion);
		act->timestamp = mrpt::Clock::fromDouble(t);
		auto acts = std::make_shared<mrpt::obs::CActionCollection>();
		acts->insert(*act);
		auto sf = std::make_shared<mrpt::obs::CSensoryFrame>();
		sf->insert(obs);
		const CPose2D p = step(acts, sf);
		return py::make_tuple(p.x(), p.y(), p.phi());
	}

	// The current map as OccupancyGrid fields, or None before the first scan is in it.
	virtual py::object map() = 0;

	// The (section, key) pairs MRPT read while building the SLAM from the INI text.
	std::vector<Key> readKeys() const
	{
		return {m_cfg.reads().begin(), m_cfg.reads().end()};
	}

   protected:
	virtual CPose2D step(
		mrpt::obs::CActionCollection::Ptr& acts, mrpt::obs::CSensoryFrame::Ptr& sf) = 0;

	RecordingConfig m_cfg;
	mrpt::obs::CActionRobotMovement2D::TMotionModelOptions m_motion;
	std::optional<CPose2D> m_last_odom;
	std::optional<double> m_last_t;
};

void seedMrpt(uint32_t seed) { mrpt::random::getRandomGenerator().randomize(seed); }

// CMetricMapBuilderICP as MRPT's icp-slam application sets it up.
class IcpSlam : public Slam
{
   public:
	IcpSlam(const std::string& ini_text, double grid_resolution, int verbosity)
		: Slam(ini_text), m_grid_resolution(grid_resolution)
	{
		m_builder.ICP_options.loadFromConfigFile(m_cfg, "MappingApplication");
		m_builder.ICP_params.loadFromConfigFile(m_cfg, "ICP");
		m_builder.options.alwaysInsertByClass.fromString(
			m_cfg.read_string("MappingApplication", "alwaysInsertByClass", ""));
		m_builder.initialize();
		m_builder.setMinLoggingLevel(static_cast<mrpt::system::VerbosityLevel>(verbosity));
	}

	py::object map() override
	{
		const auto* mm = m_builder.getCurrentlyBuiltMetricMap();
		if (auto grid = mm->mapByClass<mrpt::maps::COccupancyGridMap2D>(); grid)
			return gridToDict(*grid);
		// The shipped INI maps points only: the grid is MRPT's own COccupancyGridMap2D built
		// from the keyframes ICP-SLAM kept (its CSimpleMap), at their corrected poses.
		mrpt::maps::CSimpleMap sm;
		m_builder.getCurrentlyBuiltMap(sm);
		if (sm.empty()) return py::none();
		mrpt::maps::COccupancyGridMap2D grid(
			-10.0f, 10.0f, -10.0f, 10.0f, static_cast<float>(m_grid_resolution));
		grid.loadFromSimpleMap(sm);
		return gridToDict(grid);
	}

   protected:
	CPose2D step(
		mrpt::obs::CActionCollection::Ptr& acts, mrpt::obs::CSensoryFrame::Ptr& sf) override
	{
		m_builder.processActionObservation(*acts, *sf);
		return CPose2D(m_builder.getCurrentPoseEstimation()->getMeanVal());
	}

   private:
	mrpt::slam::CMetricMapBuilderICP m_builder;
	double m_grid_resolution;
};

// CMetricMapBuilderRBPF as MRPT's rbpf-slam application sets it up. Subclassed only to read the
// odometry it has accumulated since its last filter update (between updates MRPT's pose
// estimate stands still; the pose per scan adds that increment).
class RbpfBuilder : public mrpt::slam::CMetricMapBuilderRBPF
{
   public:
	using mrpt::slam::CMetricMapBuilderRBPF::CMetricMapBuilderRBPF;
	CPose3D pendingOdometry() const { return odoIncrementSinceLastLocalization.mean; }
};

mrpt::slam::CMetricMapBuilderRBPF::TConstructionOptions rbpfOptions(const RecordingConfig& cfg)
{
	mrpt::slam::CMetricMapBuilderRBPF::TConstructionOptions o;
	o.loadFromConfigFile(cfg, "MappingApplication");
	return o;
}

class RbpfSlam : public Slam
{
   public:
	RbpfSlam(const std::string& ini_text, int verbosity)
		: Slam(ini_text), m_builder(rbpfOptions(m_cfg))
	{
		m_builder.initialize();
		m_builder.options.enableMapUpdating = true;
		m_builder.options.debugForceInsertion = false;
		m_builder.setMinLoggingLevel(static_cast<mrpt::system::VerbosityLevel>(verbosity));
	}

	py::object map() override
	{
		const auto* mm = m_builder.getCurrentlyBuiltMetricMap();
		auto grid = mm ? mm->mapByClass<mrpt::maps::COccupancyGridMap2D>() : nullptr;
		if (!grid) return py::none();
		return gridToDict(*grid);
	}

   protected:
	CPose2D step(
		mrpt::obs::CActionCollection::Ptr& acts, mrpt::obs::CSensoryFrame::Ptr& sf) override
	{
		m_builder.processActionObservation(*acts, *sf);
		// The most likely particle's latest pose (the particle whose map is published), plus
		// the odometry since the filter last ran.
		std::deque<mrpt::math::TPose3D> path;
		m_builder.getCurrentMostLikelyPath(path);
		const CPose3D last = path.empty() ? CPose3D() : CPose3D(path.back());
		return CPose2D(last + m_builder.pendingOdometry());
	}

   private:
	RbpfBuilder m_builder;
};

// CGraphSlamEngine (2D, information-matrix edges) with a node and an edge registration
// decider and the Levenberg-Marquardt optimizer, as MRPT's graphslam-engine application
// combines them. The engine reads its INI from a file path, not from a config object.
using Graph = mrpt::graphs::CNetworkOfPoses2DInf;
namespace gs = mrpt::graphslam;

class GraphSlam : public Slam
{
   public:
	GraphSlam(
		const std::string& ini_text, const std::string& ini_path, const std::string& nrd,
		const std::string& erd)
		: Slam(ini_text)
	{
		gs::deciders::CNodeRegistrationDecider<Graph>* node_reg = nullptr;
		if (nrd == "CICPCriteriaNRD")
			node_reg = new gs::deciders::CICPCriteriaNRD<Graph>();
		else if (nrd == "CFixedIntervalsNRD")
			node_reg = new gs::deciders::CFixedIntervalsNRD<Graph>();
		else
			throw std::invalid_argument(
				"node registration decider '" + nrd +
				"' is not one of CICPCriteriaNRD, CFixedIntervalsNRD");
		gs::deciders::CEdgeRegistrationDecider<Graph>* edge_reg = nullptr;
		if (erd == "CLoopCloserERD")
			edge_reg = new gs::deciders::CLoopCloserERD<Graph>();
		else if (erd == "CICPCriteriaERD")
			edge_reg = new gs::deciders::CICPCriteriaERD<Graph>();
		else
		{
			delete node_reg;
			throw std::invalid_argument(
				"edge registration decider '" + erd +
				"' is not one of CLoopCloserERD, CICPCriteriaERD");
		}
		m_engine = std::make_unique<gs::CGraphSlamEngine<Graph>>(
			ini_path, "", "", nullptr, node_reg, edge_reg,
			new gs::optimizers::CLevMarqGSO<Graph>());
	}

	py::object map() override
	{
		if (m_steps == 0) return py::none();
		auto grid = mrpt::maps::COccupancyGridMap2D::Create();
		m_engine->getMap(grid);
		if (grid->getSizeX() == 0) return py::none();
		return gridToDict(*grid);
	}

   protected:
	CPose2D step(
		mrpt::obs::CActionCollection::Ptr& acts, mrpt::obs::CSensoryFrame::Ptr& sf) override
	{
		mrpt::obs::CObservation::Ptr none;
		m_engine->_execGraphSlamStep(acts, sf, none, m_entry);
		m_entry++;
		m_steps++;
		return m_engine->getCurrentRobotPosEstimation();
	}

   private:
	std::unique_ptr<gs::CGraphSlamEngine<Graph>> m_engine;
	size_t m_entry = 0;
	size_t m_steps = 0;
};

// The INI text MRPT will read: a file's content with the overrides written over it.
std::string mergedIni(
	const std::string& ini_text, const std::vector<std::tuple<std::string, std::string, std::string>>& overrides)
{
	mrpt::config::CConfigFileMemory cfg(ini_text);
	for (const auto& [section, key, value] : overrides) cfg.write(section, key, value);
	return cfg.getContent();
}

// Keys present in one section of an INI text (for the graph engine, whose reads cannot be
// recorded: an override must name a key its INI already has).
std::vector<std::string> iniKeys(const std::string& ini_text, const std::string& section)
{
	mrpt::config::CConfigFileMemory cfg(ini_text);
	std::vector<std::string> keys;
	cfg.getAllKeys(section, keys);
	return keys;
}

std::vector<std::string> iniSections(const std::string& ini_text)
{
	mrpt::config::CConfigFileMemory cfg(ini_text);
	std::vector<std::string> s;
	cfg.getAllSections(s);
	return s;
}

}  // namespace

PYBIND11_MODULE(mrpt_bridge, m)
{
	m.doc() = "MRPT 2.5's ICP-SLAM, RBPF grid mapping and graph SLAM, fed scan by scan.";
	m.def("scan_points", &scanPoints, py::arg("ranges"), py::arg("angle_min"),
		  py::arg("angle_increment"), py::arg("range_min"), py::arg("range_max"),
		  py::arg("laser_pose"));
	m.def("merged_ini", &mergedIni, py::arg("ini_text"), py::arg("overrides"));
	m.def("ini_keys", &iniKeys, py::arg("ini_text"), py::arg("section"));
	m.def("ini_sections", &iniSections, py::arg("ini_text"));
	m.def("seed", &seedMrpt, py::arg("seed"),
		  "Seed MRPT's global random generator (particle filter draws).");
	m.attr("MRPT_VERSION") = std::string(MRPT_version_str);

	py::class_<Slam>(m, "Slam")
		.def("process", &Slam::process, py::arg("stamp"), py::arg("ranges"),
			 py::arg("angle_min"), py::arg("angle_increment"), py::arg("range_min"),
			 py::arg("range_max"), py::arg("laser_pose"), py::arg("odom"))
		.def("map", &Slam::map)
		.def("read_keys", &Slam::readKeys);
	py::class_<IcpSlam, Slam>(m, "IcpSlam")
		.def(py::init<const std::string&, double, int>(), py::arg("ini_text"),
			 py::arg("grid_resolution"), py::arg("verbosity"));
	py::class_<RbpfSlam, Slam>(m, "RbpfSlam")
		.def(py::init<const std::string&, int>(), py::arg("ini_text"), py::arg("verbosity"));
	py::class_<GraphSlam, Slam>(m, "GraphSlam")
		.def(py::init<const std::string&, const std::string&, const std::string&,
					  const std::string&>(),
			 py::arg("ini_text"), py::arg("ini_path"), py::arg("node_registration"),
			 py::arg("edge_registration"));
}
