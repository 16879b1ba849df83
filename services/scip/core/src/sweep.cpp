#include "vantage/scip/sweep.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

namespace vantage::scip {
namespace {

constexpr double kPi = std::numbers::pi;

double wrap_pi(double a) {
  while (a > kPi) a -= 2 * kPi;
  while (a < -kPi) a += 2 * kPi;
  return a;
}

std::string deg(double rad) {
  char b[32];
  std::snprintf(b, sizeof b, "%.2f", rad * 180.0 / kPi);
  return b;
}

}  // namespace

Expected<SweepAxis> sweep_axis(const kinematics::ArmModel& arm) {
  kinematics::Joints q = arm.home();
  const geometry::Pose T0 = arm.forward(q);
  q[5] += 0.2;
  const geometry::Pose T1 = arm.forward(q);
  const double shift = (T1.translation() - T0.translation()).norm();
  if (shift > 1e-4) {
    return fail(ErrorCode::kInvalidArgument, "the sensor's optical centre is " + std::to_string(shift / 0.2 * 1e3) +
                                                 " mm off joint 6's axis: each line would need its own pose (not supported)");
  }
  const Eigen::AngleAxisd aa(Eigen::Matrix3d(T0.linear().transpose() * T1.linear()));
  SweepAxis a;
  a.axis = aa.axis() * (aa.angle() >= 0 ? 1.0 : -1.0);
  const double along = std::abs(a.axis.z());
  if (along > 0.999) {
    a.kind = SweepKind::kPropeller;
    a.axis = Eigen::Vector3d::UnitZ() * (a.axis.z() > 0 ? 1.0 : -1.0);
    a.beam_u = Eigen::Vector3d::UnitX();
    return a;
  }
  if (along < 0.01) {
    a.kind = SweepKind::kNodding;
    a.axis.z() = 0.0;
    a.axis.normalize();
    a.beam_u = a.axis;
    return a;
  }
  return fail(ErrorCode::kInvalidArgument, "joint 6's axis makes " + deg(std::acos(along)) +
                                               " degrees with the viewing axis: a swept line scanner needs 0 or 90");
}

Expected<SweepGeometry> sweep_geometry(const DeviceParameters& d, const sensor_model::SensorSpec& image, const SweepAxis& axis,
                                       int lines) {
  SweepGeometry g;
  g.axis = axis;
  g.lines = lines;
  g.half_steps = static_cast<int>(std::floor(0.5 * image.fov_rad / d.step_rad() + 1e-9));
  g.start_step = d.afrt - g.half_steps;
  g.end_step = d.afrt + g.half_steps;
  if (g.half_steps < 2 || g.start_step < d.amin || g.end_step > d.amax) {
    return fail(ErrorCode::kInvalidArgument, "a cone of " + deg(image.fov_rad) + " degrees does not fit the " + d.model +
                                                 "'s steps " + std::to_string(d.amin) + ".." + std::to_string(d.amax));
  }
  if (lines < 4) return fail(ErrorCode::kInvalidArgument, "a sweep needs at least 4 lines, not " + std::to_string(lines));
  g.spec = image;
  g.spec.width = 2 * g.half_steps;
  g.spec.fov_rad = 2 * g.half_steps * d.step_rad();
  if (axis.kind == SweepKind::kNodding) {
    g.spec.height = lines;
    // Two line spacings beyond the cone each side: its edge rows are bracketed by lines.
    g.margin_rad = 2.0 * g.spec.fov_rad / lines;
    g.turn_rad = g.spec.fov_rad + 2.0 * g.margin_rad;
  } else {
    g.spec.height = g.spec.width;
    g.turn_rad = kPi;
  }
  g.spec.min_range_m = std::max(image.min_range_m, d.dmin_mm * 1e-3);
  g.spec.max_range_m = std::min(image.max_range_m, d.dmax_mm * 1e-3);
  if (auto ok = g.spec.validate(); !ok) return std::unexpected(ok.error());
  return g;
}

void JointHistory::add(double t_s, const kinematics::Joints& q) {
  if (!samples_.empty() && t_s <= samples_.back().t_s) return;  // out of order: keep the stream monotonic
  samples_.push_back({t_s, q});
  if (samples_.size() > 20000) samples_.pop_front();
}

void JointHistory::prune_before(double t_s) {
  while (samples_.size() > 2 && samples_[1].t_s < t_s) samples_.pop_front();
}

std::optional<kinematics::Joints> JointHistory::at(double t_s, double margin_s) const {
  if (samples_.empty()) return std::nullopt;
  if (t_s <= samples_.front().t_s) {
    if (samples_.front().t_s - t_s > margin_s) return std::nullopt;
    return samples_.front().q;
  }
  if (t_s >= samples_.back().t_s) {
    if (t_s - samples_.back().t_s > margin_s) return std::nullopt;
    return samples_.back().q;
  }
  auto it = std::upper_bound(samples_.begin(), samples_.end(), t_s, [](double t, const Sample& s) { return t < s.t_s; });
  const Sample& b = *it;
  const Sample& a = *(it - 1);
  const double w = (t_s - a.t_s) / (b.t_s - a.t_s);
  return kinematics::Joints(a.q + w * (b.q - a.q));
}

float range_of(std::uint32_t v, const DeviceParameters& d, const sensor_model::SensorSpec& spec) {
  constexpr float kInf = std::numeric_limits<float>::infinity();
  if (v < static_cast<std::uint32_t>(d.dmin_mm)) return v == 0 ? kInf : std::numeric_limits<float>::quiet_NaN();
  const double r = v * 1e-3;
  if (r > spec.max_range_m) return kInf;
  if (r < spec.min_range_m) return -kInf;
  return static_cast<float>(r);
}

namespace {

/// A line the image is made of: its index among the lines, its time, its turn from the first.
struct Kept {
  std::size_t index;
  double t_s;
  double theta;
};

/// The lines in turn order, and how their turn is measured.
struct TurnedLines {
  std::vector<Kept> kept;
  geometry::Pose T_first = geometry::Pose::Identity();
  double a0 = 0.0;    ///< the first line's unwrapped turn
  double sign = 1.0;  ///< +1 when the joint turned positively
};

/// Each line's turn about joint 6's axis, relative to the first line's pose. Lines while the joint
/// was still at rest (before and after the turn) repeat a turn: the first of each is kept.
Expected<TurnedLines> turned_lines(std::span<const SweepLine> lines, const JointHistory& joints,
                                   const kinematics::ArmModel& arm, const SweepGeometry& g,
                                   const SweepSettings& settings) {
  const std::size_t values = static_cast<std::size_t>(g.end_step - g.start_step + 1);
  const bool nodding = g.axis.kind == SweepKind::kNodding;
  const Eigen::Vector3d e = g.axis.axis, z = Eigen::Vector3d::UnitZ(), ez = e.cross(z);
  struct Usable {
    std::size_t index;
    double t_s;
    double angle;  // unwrapped turn
  };
  std::vector<Usable> usable;
  TurnedLines out;
  double prev = 0.0, unwrapped = 0.0;
  for (std::size_t k = 0; k < lines.size(); ++k) {
    if (lines[k].values_mm.size() != values) continue;
    auto q = joints.at(lines[k].t_s);
    if (!q) continue;
    const geometry::Pose T = arm.forward(*q);
    if (usable.empty()) out.T_first = T;
    const Eigen::Matrix3d R = out.T_first.linear().transpose() * T.linear();
    // Joint 6 alone moves the lines: its axis stays put and the optical centre with it.
    const double tilt = std::acos(std::clamp((R * e).dot(e), -1.0, 1.0));
    const double shift = (T.translation() - out.T_first.translation()).norm();
    if (tilt > settings.max_axis_tilt_rad || shift > settings.max_origin_shift_m) {
      return fail(ErrorCode::kFailed, "the arm moved during the sweep beyond joint 6's turn: at line " +
                                          std::to_string(k) + " joint 6's axis had tilted " + deg(tilt) +
                                          " degrees and the optical centre moved " + std::to_string(shift * 1e3) + " mm");
    }
    const Eigen::Vector3d rz = R * z;
    const double a = nodding ? std::atan2(rz.dot(ez), rz.dot(z)) : std::atan2(R(1, 0), R(0, 0));
    if (usable.empty()) {
      prev = unwrapped = a;
    } else {
      unwrapped += wrap_pi(a - prev);
      prev = a;
    }
    usable.push_back({k, lines[k].t_s, unwrapped});
  }
  if (usable.size() < 2) {
    return fail(ErrorCode::kFailed, "the sweep has " + std::to_string(usable.size()) +
                                        " line(s) with a joint state at their time, of " + std::to_string(lines.size()) +
                                        " received");
  }
  out.a0 = usable.front().angle;
  out.sign = usable.back().angle >= out.a0 ? 1.0 : -1.0;
  double last_theta = -1.0;
  for (const auto& u : usable) {
    const double theta = out.sign * (u.angle - out.a0);
    if (theta <= last_theta + 1e-5) continue;
    out.kept.push_back({u.index, u.t_s, theta});
    last_theta = theta;
  }
  return out;
}

/// The image's reference turn and time: nodding, the middle of the turn (the view the sweep is
/// centred on); propeller, the first line.
std::pair<double, double> reference_turn(const std::vector<Kept>& kept, bool nodding, double turned_rad) {
  double theta_ref = 0.0, t_ref = kept.front().t_s;
  if (nodding) {
    theta_ref = 0.5 * turned_rad;
    auto it = std::lower_bound(kept.begin(), kept.end(), theta_ref, [](const Kept& k, double t) { return k.theta < t; });
    if (it == kept.begin()) ++it;
    const Kept& hi = *it;
    const Kept& lo = *(it - 1);
    t_ref = lo.t_s + (hi.t_s - lo.t_s) * (theta_ref - lo.theta) / std::max(1e-12, hi.theta - lo.theta);
  }
  return {theta_ref, t_ref};
}

/// Ranges between the kept lines: a pixel's turn and beam angle to a range.
class LineResampler {
 public:
  LineResampler(std::span<const SweepLine> lines, const std::vector<Kept>& kept, const DeviceParameters& device,
                const SweepGeometry& g, double nominal)
      : lines_(lines),
        kept_(kept),
        device_(device),
        g_(g),
        nominal_(nominal),
        step_(device.step_rad()),
        values_(static_cast<std::size_t>(g.end_step - g.start_step + 1)) {}

  /// One candidate: the line pair around turn `theta`, beam angle `alpha`; false if uncovered.
  bool lookup(double theta, double alpha, float& out) const {
    if (theta < 0.0 || theta > kept_.back().theta) return false;
    auto it = std::upper_bound(kept_.begin(), kept_.end(), theta, [](double t, const Kept& k) { return t < k.theta; });
    std::size_t k1 = static_cast<std::size_t>(it - kept_.begin());
    if (k1 == kept_.size()) k1 = kept_.size() - 1;
    if (k1 == 0) k1 = 1;
    const std::size_t k0 = k1 - 1;
    const double gap = kept_[k1].theta - kept_[k0].theta;
    if (gap > 2.5 * nominal_) return false;  // lines missing here: never bridged
    const double w = std::clamp((theta - kept_[k0].theta) / gap, 0.0, 1.0);
    const double f = alpha / step_ + g_.half_steps;
    int i0 = static_cast<int>(std::floor(f));
    i0 = std::clamp(i0, 0, static_cast<int>(values_) - 2);
    const double w2 = std::clamp(f - i0, 0.0, 1.0);
    const float a = sample(k0, i0), b = sample(k0, i0 + 1), c = sample(k1, i0), d = sample(k1, i0 + 1);
    if (std::isfinite(a) && std::isfinite(b) && std::isfinite(c) && std::isfinite(d)) {
      const float lo = std::min({a, b, c, d}), hi = std::max({a, b, c, d});
      if (hi - lo <= std::max(0.02f, 0.03f * lo)) {  // one surface: interpolate
        out = static_cast<float>((1 - w) * ((1 - w2) * a + w2 * b) + w * ((1 - w2) * c + w2 * d));
        return true;
      }
    }
    // An edge or a special value: the nearest sample, never a blend across it.
    out = sample(w < 0.5 ? k0 : k1, w2 < 0.5 ? i0 : i0 + 1);
    return true;
  }

 private:
  float sample(std::size_t kept_index, int i) const {
    return range_of(lines_[kept_[kept_index].index].values_mm[static_cast<std::size_t>(i)], device_, g_.spec);
  }

  std::span<const SweepLine> lines_;
  const std::vector<Kept>& kept_;
  const DeviceParameters& device_;
  const SweepGeometry& g_;
  double nominal_;
  double step_;
  std::size_t values_;
};

/// Every pixel of the cone from the lines: `M` turns the image frame into the first line's.
void fill_image(sensor_model::RangeImage& image, const LineResampler& lines, const TurnedLines& turned,
                const SweepGeometry& g, const Eigen::Matrix3d& M, SweepStats& stats) {
  const sensor_model::SensorSpec& spec = g.spec;
  const bool nodding = g.axis.kind == SweepKind::kNodding;
  const Eigen::Vector3d e = g.axis.axis, z = Eigen::Vector3d::UnitZ(), ez = e.cross(z);
  const double sign = turned.sign;
  for (int v = 0; v < spec.height; ++v) {
    for (int u = 0; u < spec.width; ++u) {
      if (!sensor_model::in_cone(spec, u, v)) continue;
      ++stats.pixels_in_cone;
      float r = std::numeric_limits<float>::quiet_NaN();
      if (nodding) {
        // The pixel's ray in the first line's frame: its beam angle along the axis, its turn about it.
        const Eigen::Vector3d d = M * sensor_model::ray_direction(spec, u, v);
        const double alpha = std::asin(std::clamp(d.dot(g.axis.beam_u), -1.0, 1.0));
        const double theta = sign * std::atan2(d.dot(ez), d.dot(z));
        lines.lookup(theta, alpha, r);
      } else {
        const auto pa = sensor_model::pixel_angles(spec, u, v);
        const double t = std::hypot(pa.ax_rad, pa.ay_rad);
        const double psi = t > 0 ? std::atan2(pa.ay_rad, pa.ax_rad) : 0.0;
        double theta = std::fmod(sign * (psi - turned.a0), 2 * kPi);
        if (theta < 0) theta += 2 * kPi;
        // On the line's positive half at turn theta, or its negative half half a turn away.
        if (!lines.lookup(theta, t, r)) lines.lookup(theta >= kPi ? theta - kPi : theta + kPi, -t, r);
      }
      image.ranges_m[static_cast<std::size_t>(v * spec.width + u)] = r;
      if (std::isfinite(r)) ++stats.pixels_valid;
    }
  }
}

}  // namespace

Expected<sensor_model::RangeImage> assemble_sweep(std::span<const SweepLine> lines, const JointHistory& joints,
                                                  const kinematics::ArmModel& arm, const DeviceParameters& device,
                                                  const SweepGeometry& g, const SweepSettings& settings,
                                                  std::uint64_t sequence, SweepStats* stats_out) {
  SweepStats stats;
  stats.lines_received = static_cast<int>(lines.size());
  stats.lines_expected = settings.lines;
  const sensor_model::SensorSpec& spec = g.spec;
  const bool nodding = g.axis.kind == SweepKind::kNodding;
  auto refuse = [&](std::string why) -> Expected<sensor_model::RangeImage> {
    if (stats_out) *stats_out = stats;
    return fail(ErrorCode::kFailed, std::move(why));
  };
  auto turned = turned_lines(lines, joints, arm, g, settings);
  if (!turned) return refuse(turned.error().message);
  const std::vector<Kept>& kept = turned->kept;
  stats.lines_used = static_cast<int>(kept.size());
  stats.turned_rad = kept.back().theta;
  const double needed = nodding ? spec.fov_rad : kPi;
  const double nominal = needed / std::max(1, settings.lines);
  if (stats.turned_rad < needed - 1.5 * nominal) {
    return refuse("the sweep turned " + deg(stats.turned_rad) + " degrees, not the " + deg(needed) + " the cone needs");
  }
  const auto [theta_ref, t_ref] = reference_turn(kept, nodding, stats.turned_rad);
  auto q_ref = joints.at(t_ref);
  if (!q_ref) return refuse("no joint state at the sweep's reference time");
  const geometry::Pose T_ref = arm.forward(*q_ref);
  const Eigen::Matrix3d M = turned->T_first.linear().transpose() * T_ref.linear();  // image frame -> first line's

  // Lines over the cone: too many missing and the sweep is refused, never fused partially.
  int in_cone = 0;
  for (const auto& k : kept) {
    if (nodding ? std::abs(k.theta - theta_ref) <= 0.5 * spec.fov_rad + 0.5 * nominal : k.theta <= kPi + 0.5 * nominal) ++in_cone;
  }
  const double missing = 1.0 - std::min(1.0, static_cast<double>(in_cone) / std::max(1, settings.lines));
  if (missing > settings.max_missing_fraction) {
    return refuse("the sweep lost " + std::to_string(settings.lines - in_cone) + " of " + std::to_string(settings.lines) + " lines (" +
                  std::to_string(static_cast<int>(std::lround(missing * 100))) + " % > " +
                  std::to_string(static_cast<int>(std::lround(settings.max_missing_fraction * 100))) + " %)");
  }

  sensor_model::RangeImage image;
  image.sequence = sequence;
  image.stamp_s = t_ref;
  image.spec = spec;
  image.T_world_sensor = T_ref;
  image.joints_rad = *q_ref;
  image.ranges_m.assign(static_cast<std::size_t>(spec.pixel_count()), std::numeric_limits<float>::quiet_NaN());
  fill_image(image, LineResampler(lines, kept, device, g, nominal), *turned, g, M, stats);
  if (stats_out) *stats_out = stats;
  return image;
}

namespace {

/// Connects when the link is down, then starts the lines streaming (MD) and the motion.
Expected<void> start_sweep(Driver& driver, const SweepMotion& motion, const MeasureCommand& md, int attempt) {
  if (!driver.is_open()) {
    if (auto c = driver.connect(); !c) return std::unexpected(c.error());
  }
  if (motion.prepare) {
    if (auto ok = motion.prepare(attempt); !ok) return ok;
  }
  if (auto ok = driver.start(md); !ok) return ok;
  if (auto ok = motion.start(attempt); !ok) {
    driver.stop();
    return ok;
  }
  return {};
}

struct StreamedLines {
  std::vector<SweepLine> lines;
  bool overran = false;  ///< the motion did not end within its time
};

/// Reads until the turn is over and one more line has come (the last line of the turn). An error
/// when the link is lost (a silent link is closed, to be reconnected on the next attempt).
Expected<StreamedLines> stream_lines(Driver& driver, const SweepMotion& motion, std::chrono::milliseconds period) {
  StreamedLines out;
  std::vector<SweepLine>& lines = out.lines;
  const auto deadline = std::chrono::steady_clock::now() + motion.max_duration;
  double done_at = -1.0;
  for (;;) {
    auto line = driver.next_line(4 * period + std::chrono::milliseconds(200));
    if (!line) return std::unexpected(line.error());
    if (!*line) {
      // A streaming device that says nothing for several lines is gone (a serial link has no
      // "closed"): drop the link, reconnect on the next attempt.
      Error e{ErrorCode::kTimeout, driver.address().text + ": no line within " +
                                       std::to_string((4 * period + std::chrono::milliseconds(200)).count()) +
                                       " ms while streaming"};
      driver.close();
      return std::unexpected(std::move(e));
    }
    lines.push_back(SweepLine{(*line)->host_time_s, std::move((*line)->values_mm)});
    const double now = lines.empty() ? 0.0 : lines.back().t_s;
    if (done_at < 0 && motion.done(std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count())) {
      done_at = now;
    }
    if (done_at >= 0 && !lines.empty() && lines.back().t_s > done_at) break;
    if (std::chrono::steady_clock::now() > deadline) {
      out.overran = true;
      break;
    }
  }
  return out;
}

}  // namespace

Expected<sensor_model::RangeImage> run_sweep(Driver& driver, const kinematics::ArmModel& arm, const SweepGeometry& g,
                                             const SweepSettings& settings, std::uint64_t sequence, const SweepMotion& motion,
                                             int attempts, SweepReport* report) {
  SweepReport local;
  SweepReport& rep = report ? *report : local;
  rep = SweepReport{};
  MeasureCommand md;
  md.continuous = true;
  md.three_chars = true;
  md.start_step = g.start_step;
  md.end_step = g.end_step;
  md.cluster = 1;
  md.scans = 0;
  const auto period = std::chrono::milliseconds(static_cast<long>(std::ceil(driver.info().params.line_period_s() * 1e3)));
  Error last{ErrorCode::kFailed, "no attempt made"};
  for (int attempt = 1; attempt <= std::max(1, attempts); ++attempt) {
    rep.attempts = attempt;
    auto failed = [&](const Error& e) {
      last = e;
      rep.failures.push_back(e.message);
    };
    if (auto ok = start_sweep(driver, motion, md, attempt); !ok) {
      failed(ok.error());
      continue;
    }
    auto streamed = stream_lines(driver, motion, period);
    if (!streamed) {
      failed(streamed.error());
      continue;  // reconnected on the next attempt
    }
    const std::vector<SweepLine>& lines = streamed->lines;
    if (auto ok = driver.stop(); !ok) {
      failed(ok.error());
      continue;
    }
    if (streamed->overran) {
      failed(Error{ErrorCode::kTimeout, "the sweep's motion did not end within " + std::to_string(motion.max_duration.count()) + " ms"});
      continue;
    }
    if (!lines.empty()) rep.duration_s = lines.back().t_s - lines.front().t_s;
    auto image = assemble_sweep(lines, motion.joints(), arm, driver.info().params, g, settings, sequence, &rep.stats);
    if (!image) {
      failed(image.error());
      continue;
    }
    return image;
  }
  return fail(last.code, driver.address().text + ": sweep failed after " + std::to_string(rep.attempts) + " attempt(s): " + last.message);
}

}  // namespace vantage::scip
