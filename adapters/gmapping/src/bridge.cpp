// gmapping_bridge: openslam_gmapping's GridSlamProcessor (the RBPF of GMapping), fed scan by
// scan, as a pybind11 extension. The library is the original's, built from its sources. What
// the adapter adds is what ROS's slam_gmapping node (gmapping/src/slam_gmapping.cpp of
// ros-perception/slam_gmapping) does around it, because that is how GMapping is run and part of
// its results: its parameter defaults (the node's Params, filled from Python), the "centered
// laser" frame and beam angles of initMapper, the range filtering and reversal of addScan, the
// map -> odom correction taken from the best particle after every scan the filter processed
// (processScan's distance thresholds, linearUpdate/angularUpdate/temporalUpdate, are the
// library's), and updateMap's map: the best particle's trajectory re-registered into a fresh
// ScanMatcherMap, thresholded at occ_thresh.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <gmapping/gridfastslam/gridslamprocessor.h>
#include <gmapping/scanmatcher/scanmatcher.h>
#include <gmapping/scanmatcher/smmap.h>
#include <gmapping/sensor/sensor_odometry/odometrysensor.h>
#include <gmapping/sensor/sensor_range/rangereading.h>
#include <gmapping/sensor/sensor_range/rangesensor.h>
#include <gmapping/utils/stat.h>

namespace py = pybind11;
using GMapping::OrientedPoint;

namespace
{
// slam_gmapping's parameters (SlamGMapping::init, initMapper); defaults set from Python.
struct Params
{
	double maxUrange = -1, maxRange = -1;  // < 0: slam_gmapping's default from the first scan
	double minimumScore, sigma;
	int kernelSize;
	double lstep, astep;
	int iterations;
	double lsigma, ogain;
	int lskip;
	double srr, srt, str, stt, linearUpdate, angularUpdate, temporalUpdate, resampleThreshold;
	int particles;
	double xmin, ymin, xmax, ymax, delta, occ_thresh;
	double llsamplerange, llsamplestep, lasamplerange, lasamplestep;
	unsigned long seed;
};

using Ranges = py::array_t<float, py::array::c_style | py::array::forcecast>;

OrientedPoint compose(const OrientedPoint& a, const OrientedPoint& b)
{
	const double c = std::cos(a.theta), s = std::sin(a.theta);
	return OrientedPoint(a.x + c * b.x - s * b.y, a.y + s * b.x + c * b.y, a.theta + b.theta);
}

OrientedPoint inverse(const OrientedPoint& a)
{
	const double c = std::cos(a.theta), s = std::sin(a.theta);
	return OrientedPoint(-c * a.x - s * a.y, s * a.x - c * a.y, -a.theta);
}

double wrap(double a) { return std::atan2(std::sin(a), std::cos(a)); }

// addScan of slam_gmapping: readings below range_min become range_max ("the mapper won't"
// filter them), in reverse order where the increment is negative. Not in the original: a NaN
// reading (no measurement) becomes range_max too (the original would pass NaN on).
std::vector<double> gmappingRanges(const Ranges& ranges, double range_min, double range_max, bool reverse)
{
	const auto r = ranges.unchecked<1>();
	const py::ssize_t n = r.shape(0);
	std::vector<double> out(static_cast<size_t>(n));
	for (py::ssize_t i = 0; i < n; i++)
	{
		const double v = r(reverse ? n - 1 - i : i);
		out[static_cast<size_t>(i)] = (std::isnan(v) || v < range_min) ? range_max : v;
	}
	return out;
}

// The centered laser of initMapper: the laser frame turned to the middle of the scan.
double angleCenter(double angle_min, double angle_increment, size_t n)
{
	const double angle_max = angle_min + angle_increment * static_cast<double>(n - 1);
	return (angle_min + angle_max) / 2;
}

class Gmapping
{
   public:
	explicit Gmapping(const Params& p) : m_p(p) { m_gsp = std::make_unique<GMapping::GridSlamProcessor>(); }

	// One scan with the base's odometry pose at its stamp (or none): the base pose in the map
	// frame, map -> odom (slam_gmapping's correction) applied to the odometry.
	py::tuple process(
		double stamp, const Ranges& ranges, double angle_min, double angle_increment,
		double range_min, double range_max, std::vector<double> laser_pose,
		std::optional<std::vector<double>> odom)
	{
		if (laser_pose.size() != 3) throw std::invalid_argument("laser_pose must be [x, y, yaw]");
		const size_t n = static_cast<size_t>(ranges.shape(0));
		if (n < 2) throw std::invalid_argument("a scan needs at least 2 beams");
		OrientedPoint base(0, 0, 0);
		if (odom)
		{
			if (odom->size() != 3) throw std::invalid_argument("odom must be [x, y, yaw]");
			base = OrientedPoint((*odom)[0], (*odom)[1], (*odom)[2]);
		}
		if (m_throttle_count++ % m_throttle == 0)
		{
			if (!m_laser) initMapper(ranges, angle_min, angle_increment, range_max, laser_pose, base);
			addScan(stamp, ranges, range_min, range_max, laser_pose, base);
		}
		const OrientedPoint p = compose(m_map_to_odom, base);
		return py::make_tuple(p.x, p.y, wrap(p.theta));
	}

	// updateMap of slam_gmapping: the best particle's trajectory registered into a new map;
	// cells > occ_thresh are 100, others 0, never observed -1. None before the first scan.
	py::object map()
	{
		if (!m_laser) return py::none();
		GMapping::ScanMatcher matcher;
		matcher.setLaserParameters(m_beams, m_laser_angles.data(), m_laser->getPose());
		matcher.setlaserMaxRange(m_maxRange);
		matcher.setusableRange(m_maxUrange);
		matcher.setgenerateMap(true);
		const auto& best = m_gsp->getParticles()[m_gsp->getBestParticleIndex()];
		GMapping::Point center((m_xmin + m_xmax) / 2.0, (m_ymin + m_ymax) / 2.0);
		GMapping::ScanMatcherMap smap(center, m_xmin, m_ymin, m_xmax, m_ymax, m_p.delta);
		for (auto* node = best.node; node; node = node->parent)
		{
			if (!node->reading) continue;
			matcher.invalidateActiveArea();
			matcher.computeActiveArea(smap, node->pose, &((*node->reading)[0]));
			matcher.registerScan(smap, node->pose, &((*node->reading)[0]));
		}
		// the map may have grown: slam_gmapping keeps its new bounds for the next map
		const GMapping::Point wmin = smap.map2world(GMapping::IntPoint(0, 0));
		const GMapping::Point wmax =
			smap.map2world(GMapping::IntPoint(smap.getMapSizeX(), smap.getMapSizeY()));
		m_xmin = wmin.x, m_ymin = wmin.y, m_xmax = wmax.x, m_ymax = wmax.y;
		// Cropped to the cells some scan observed (slam_gmapping publishes the whole grid,
		// 4000 x 4000 cells with its defaults; outside the crop every cell is unknown).
		const int W = smap.getMapSizeX(), H = smap.getMapSizeY();
		int x0 = W, y0 = H, x1 = -1, y1 = -1;
		for (int x = 0; x < W; x++)
			for (int y = 0; y < H; y++)
				if (static_cast<double>(smap.cell(GMapping::IntPoint(x, y))) >= 0)
					x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
		if (x1 < 0) return py::none();
		const int w = x1 - x0 + 1, h = y1 - y0 + 1;
		py::array_t<int8_t> data({static_cast<py::ssize_t>(h), static_cast<py::ssize_t>(w)});
		auto d = data.mutable_unchecked<2>();
		for (int x = 0; x < w; x++)
			for (int y = 0; y < h; y++)
			{
				const double occ = smap.cell(GMapping::IntPoint(x0 + x, y0 + y));
				d(y, x) = occ < 0 ? int8_t(-1) : (occ > m_p.occ_thresh ? int8_t(100) : int8_t(0));
			}
		// slam_gmapping's origin: map2world of cell (0, 0), i.e. that cell's centre
		py::dict out;
		out["resolution"] = m_p.delta;
		out["origin_x"] = wmin.x + x0 * m_p.delta;
		out["origin_y"] = wmin.y + y0 * m_p.delta;
		out["data"] = data;
		return out;
	}

	void setThrottle(int t)
	{
		if (t < 1) throw std::invalid_argument("throttle_scans must be at least 1");
		m_throttle = t;
	}
	int processed() const { return m_processed; }

   private:
	void initMapper(
		const Ranges& ranges, double angle_min, double angle_increment, double range_max,
		const std::vector<double>& laser_pose, const OrientedPoint& base)
	{
		m_beams = static_cast<unsigned>(ranges.shape(0));
		m_reverse = angle_increment < 0;  // angle_min > angle_max, the laser mounted upwards
		const double center = angleCenter(angle_min, angle_increment, m_beams);
		m_centered = compose(OrientedPoint(laser_pose[0], laser_pose[1], laser_pose[2]),
							 OrientedPoint(0, 0, center));
		// symmetric, increasing angles in the centered laser frame (for the map)
		m_laser_angles.resize(m_beams);
		double theta = -std::fabs(angle_increment * (m_beams - 1)) / 2;
		for (unsigned i = 0; i < m_beams; i++, theta += std::fabs(angle_increment)) m_laser_angles[i] = theta;
		m_maxRange = m_p.maxRange >= 0 ? m_p.maxRange : range_max - 0.01;
		m_maxUrange = m_p.maxUrange >= 0 ? m_p.maxUrange : m_maxRange;
		m_laser = std::make_unique<GMapping::RangeSensor>(
			"FLASER", m_beams, std::fabs(angle_increment), OrientedPoint(0, 0, 0), 0.0, m_maxRange);
		GMapping::SensorMap smap;
		smap.insert(std::make_pair(m_laser->getName(), m_laser.get()));
		m_gsp->setSensorMap(smap);
		m_odom_sensor = std::make_unique<GMapping::OdometrySensor>("odom");
		const OrientedPoint initial = compose(base, m_centered);
		m_gsp->setMatchingParameters(m_maxUrange, m_maxRange, m_p.sigma, m_p.kernelSize, m_p.lstep,
									 m_p.astep, m_p.iterations, m_p.lsigma, m_p.ogain, m_p.lskip);
		m_gsp->setMotionModelParameters(m_p.srr, m_p.srt, m_p.str, m_p.stt);
		m_gsp->setUpdateDistances(m_p.linearUpdate, m_p.angularUpdate, m_p.resampleThreshold);
		m_gsp->setUpdatePeriod(m_p.temporalUpdate);
		m_gsp->setgenerateMap(false);
		m_gsp->GridSlamProcessor::init(m_p.particles, m_p.xmin, m_p.ymin, m_p.xmax, m_p.ymax,
									   m_p.delta, initial);
		m_gsp->setllsamplerange(m_p.llsamplerange);
		m_gsp->setllsamplestep(m_p.llsamplestep);
		m_gsp->setlasamplerange(m_p.lasamplerange);
		m_gsp->setlasamplestep(m_p.lasamplestep);
		m_gsp->setminimumScore(m_p.minimumScore);
		GMapping::sampleGaussian(1, m_p.seed);  // "Call the sampling function once to set the seed."
		m_xmin = m_p.xmin, m_ymin = m_p.ymin, m_xmax = m_p.xmax, m_ymax = m_p.ymax;
	}

	void addScan(
		double stamp, const Ranges& ranges, double range_min, double range_max,
		const std::vector<double>& laser_pose, const OrientedPoint& base)
	{
		if (static_cast<unsigned>(ranges.shape(0)) != m_beams) return;  // as slam_gmapping
		const auto values = gmappingRanges(ranges, range_min, range_max, m_reverse);
		GMapping::RangeReading reading(m_beams, values.data(), m_laser.get(), stamp);
		const OrientedPoint odom_pose = compose(base, m_centered);
		reading.setPose(odom_pose);
		if (!m_gsp->processScan(reading)) return;
		m_processed++;
		const OrientedPoint mpose = m_gsp->getParticles()[m_gsp->getBestParticleIndex()].pose;
		// map -> odom = (odom -> laser * laser -> map)^-1, then map -> base = map -> odom * base
		const OrientedPoint map_to_laser_odom = compose(mpose, inverse(odom_pose));
		m_map_to_odom = map_to_laser_odom;
	}

	Params m_p;
	std::unique_ptr<GMapping::GridSlamProcessor> m_gsp;
	std::unique_ptr<GMapping::RangeSensor> m_laser;
	std::unique_ptr<GMapping::OdometrySensor> m_odom_sensor;
	std::vector<double> m_laser_angles;
	unsigned m_beams = 0;
	bool m_reverse = false;
	OrientedPoint m_centered{0, 0, 0};
	OrientedPoint m_map_to_odom{0, 0, 0};
	double m_maxRange = 0, m_maxUrange = 0;
	double m_xmin = 0, m_ymin = 0, m_xmax = 0, m_ymax = 0;
	int m_throttle = 1, m_throttle_count = 0, m_processed = 0;
};

// The library's own reading of a scan as the adapter gives it: the points
// RangeReading::cartesianForm makes of it (its RangeSensor's beam angles), at the centered
// laser's pose on the base (the base at the origin). Beams at or beyond maxRange give none.
py::array_t<double> scanPoints(
	const Ranges& ranges, double angle_min, double angle_increment, double range_min,
	double range_max, std::vector<double> laser_pose)
{
	if (laser_pose.size() != 3) throw std::invalid_argument("laser_pose must be [x, y, yaw]");
	const unsigned n = static_cast<unsigned>(ranges.shape(0));
	const double max_range = range_max - 0.01;  // slam_gmapping's maxRange default
	const OrientedPoint centered = compose(OrientedPoint(laser_pose[0], laser_pose[1], laser_pose[2]),
										   OrientedPoint(0, 0, angleCenter(angle_min, angle_increment, n)));
	GMapping::RangeSensor sensor("FLASER", n, std::fabs(angle_increment), centered, 0.0, max_range);
	const auto values = gmappingRanges(ranges, range_min, range_max, angle_increment < 0);
	GMapping::RangeReading reading(n, values.data(), &sensor, 0.0);
	std::vector<GMapping::Point> pts = reading.cartesianForm(max_range);
	std::vector<GMapping::Point> kept;
	for (unsigned i = 0; i < n; i++)
		if (values[i] < max_range) kept.push_back(pts[i]);
	py::array_t<double> out({static_cast<py::ssize_t>(kept.size()), py::ssize_t{2}});
	auto o = out.mutable_unchecked<2>();
	for (size_t i = 0; i < kept.size(); i++) o(i, 0) = kept[i].x, o(i, 1) = kept[i].y;
	return out;
}

}  // namespace

PYBIND11_MODULE(gmapping_bridge, m)
{
	m.doc() = "openslam_gmapping's GridSlamProcessor run as ROS's slam_gmapping runs it, scan by scan.";
	m.def("scan_points", &scanPoints, py::arg("ranges"), py::arg("angle_min"),
		  py::arg("angle_increment"), py::arg("range_min"), py::arg("range_max"),
		  py::arg("laser_pose"));
	py::class_<Params>(m, "Params")
		.def(py::init<>())
#define FIELD(name) .def_readwrite(#name, &Params::name)
		FIELD(maxUrange) FIELD(maxRange) FIELD(minimumScore) FIELD(sigma) FIELD(kernelSize)
		FIELD(lstep) FIELD(astep) FIELD(iterations) FIELD(lsigma) FIELD(ogain) FIELD(lskip)
		FIELD(srr) FIELD(srt) FIELD(str) FIELD(stt) FIELD(linearUpdate) FIELD(angularUpdate)
		FIELD(temporalUpdate) FIELD(resampleThreshold) FIELD(particles) FIELD(xmin) FIELD(ymin)
		FIELD(xmax) FIELD(ymax) FIELD(delta) FIELD(occ_thresh) FIELD(llsamplerange)
		FIELD(llsamplestep) FIELD(lasamplerange) FIELD(lasamplestep) FIELD(seed);
#undef FIELD
	py::class_<Gmapping>(m, "Gmapping")
		.def(py::init<const Params&>(), py::arg("params"))
		.def("process", &Gmapping::process, py::arg("stamp"), py::arg("ranges"),
			 py::arg("angle_min"), py::arg("angle_increment"), py::arg("range_min"),
			 py::arg("range_max"), py::arg("laser_pose"), py::arg("odom"))
		.def("map", &Gmapping::map)
		.def("set_throttle", &Gmapping::setThrottle, py::arg("throttle_scans"))
		.def("processed", &Gmapping::processed);
}
