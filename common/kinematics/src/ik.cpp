// The ortho-parallel model of Brandstoetter, Angerer, Hofbaur (2014): derivation of its parameters
// from a URDF chain, its forward kinematics and the closed-form inverse with all 8 branches.
//
// Conventions (the paper's Fig. 2): base frame B with z along axis 1; at theta = 0 the arm points
// up, axes 2 and 3 are along y, the forearm (axis 4) along z, axis 5 along y, axis 6 along z.
// Wrist centre C = Rz(t1) * (a1 + c2 sin t2 + a2 cos t23 + c3 sin t23, b, c2 cos t2 - a2 sin t23 + c3 cos t23)
//                  + (0, 0, c1),  R_B_E = Rz(t1) Ry(t23) Rz(t4) Ry(t5) Rz(t6),  p_E = C + c4 z_E.
// The inverse below inverts exactly this model with atan2 only (no acos), so it is well conditioned
// everywhere except at the singular sets, which are detected and flagged.

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <string>

#include "arm_model_impl.hpp"

namespace vantage::kinematics {

using geometry::Pose;

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kTwoPi = 2.0 * std::numbers::pi;

Eigen::Matrix3d rot_z(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix(); }
Eigen::Matrix3d rot_y(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()).toRotationMatrix(); }

Eigen::Vector3d closest_point_between_lines(const Eigen::Vector3d& p1, const Eigen::Vector3d& u1, const Eigen::Vector3d& p2,
                                            const Eigen::Vector3d& u2, bool& parallel) {
  const Eigen::Vector3d w = p1 - p2;
  const double b = u1.dot(u2), d = u1.dot(w), e = u2.dot(w);
  const double den = 1.0 - b * b;
  parallel = den < 1e-12;
  if (parallel) return p1;
  const double s = (b * e - d) / den;
  const double t = (e - b * d) / den;
  return 0.5 * ((p1 + s * u1) + (p2 + t * u2));
}

double line_distance(const Eigen::Vector3d& x, const Eigen::Vector3d& p, const Eigen::Vector3d& u) {
  return (x - p).cross(u).norm();
}

}  // namespace

Pose ortho_parallel_forward(const OrthoParallelParams& p, const Joints& t) {
  const double t23 = t[1] + t[2];
  const double s1 = std::sin(t[0]), co1 = std::cos(t[0]);
  const double s2 = std::sin(t[1]), co2 = std::cos(t[1]);
  const double s23 = std::sin(t23), co23 = std::cos(t23);
  const double cx1 = p.a1 + p.c2 * s2 + p.a2 * co23 + p.c3 * s23;
  const double cz = p.c1 + p.c2 * co2 - p.a2 * s23 + p.c3 * co23;
  const Eigen::Vector3d C(co1 * cx1 - s1 * p.b, s1 * cx1 + co1 * p.b, cz);
  Pose T = Pose::Identity();
  T.linear() = rot_z(t[0]) * rot_y(t23) * rot_z(t[3]) * rot_y(t[4]) * rot_z(t[5]);
  T.translation() = C + p.c4 * T.linear().col(2);
  return T;
}

namespace detail {

namespace {

constexpr double kDeriveTol = 1e-6;

[[noreturn]] void not_ortho_parallel(const std::string& source, const std::string& what) {
  throw ConfigError(source + ": not an ortho-parallel arm with a spherical wrist: " + what);
}

/// The wrist's angles at q = 0 (theta4, theta5 offsets, axis 6's sign and c4) from axes 5 and 6 in
/// the paper's base frame, the forearm's theta2 + theta3 and where the flange and wrist centre are.
void derive_wrist(OrthoParallelParams& P, double t23, const Eigen::Vector3d& u5B, Eigen::Vector3d v6,
                  const Eigen::Vector3d& flangeB, const Eigen::Vector3d& WB, const std::string& source) {
  const Eigen::Matrix3d Rc = rot_y(t23);
  const Eigen::Vector3d w5 = Rc.transpose() * u5B;
  if (std::abs(w5.z()) > kDeriveTol) not_ortho_parallel(source, "axis 5 is not perpendicular to axis 4");
  P.sign[4] = 1;
  P.offset_rad[3] = std::atan2(-w5.x(), w5.y());
  const Eigen::Matrix3d R4 = Rc * rot_z(P.offset_rad[3]);
  // Axis 6 points away from the wrist centre towards the flange (c4 >= 0).
  P.sign[5] = (flangeB - WB).dot(v6) >= 0.0 ? 1 : -1;
  v6 *= P.sign[5];
  const Eigen::Vector3d w6 = R4.transpose() * v6;
  if (std::abs(w6.y()) > kDeriveTol) not_ortho_parallel(source, "axis 6 is not perpendicular to axis 5");
  P.offset_rad[4] = std::atan2(w6.x(), w6.z());
  P.offset_rad[5] = 0.0;
  P.c4 = (flangeB - WB).dot(v6);
}

}  // namespace

OrthoParallelParams derive_params(const ArmModel::Impl& arm, const std::string& source) {
  auto fail_geom = [&](const std::string& what) { not_ortho_parallel(source, what); };
  constexpr double kTol = kDeriveTol;
  // Joint axes at q = 0 in the base link frame.
  std::array<Eigen::Vector3d, 6> p, u;
  Pose F = Pose::Identity();
  for (int i = 0; i < 6; ++i) {
    F = F * arm.T_parent_joint[i];
    p[i] = F.translation();
    u[i] = F.linear() * arm.axis[i];
  }
  const Pose T_base_flange0 = arm.chain(Joints::Zero());

  if (std::abs(u[0].dot(u[1])) > kTol) fail_geom("axis 2 is not perpendicular to axis 1");
  if (u[1].cross(u[2]).norm() > kTol) fail_geom("axes 2 and 3 are not parallel");
  OrthoParallelParams P;
  // Paper base frame: z along axis 1, y along axis 2 at q = 0, origin on axis 1 level with the
  // base link's origin (the robot's foot), so that c1 is the shoulder height as in the paper.
  const Eigen::Vector3d zB = u[0];
  const Eigen::Vector3d yB = (u[1] - u[1].dot(zB) * zB).normalized();
  const Eigen::Vector3d xB = yB.cross(zB);
  P.T_base_B = Pose::Identity();
  P.T_base_B.linear().col(0) = xB;
  P.T_base_B.linear().col(1) = yB;
  P.T_base_B.linear().col(2) = zB;
  P.T_base_B.translation() = p[0] - p[0].dot(zB) * zB;
  const Pose T_B_base = P.T_base_B.inverse();
  auto inB = [&](const Eigen::Vector3d& x) -> Eigen::Vector3d { return T_B_base * x; };
  auto dirB = [&](const Eigen::Vector3d& v) -> Eigen::Vector3d { return T_B_base.linear() * v; };

  // Spherical wrist: axes 4, 5, 6 meet in the wrist centre W.
  bool parallel = false;
  const Eigen::Vector3d W = closest_point_between_lines(p[3], u[3], p[4], u[4], parallel);
  if (parallel) fail_geom("axes 4 and 5 are parallel");
  if (line_distance(W, p[3], u[3]) > kTol || line_distance(W, p[4], u[4]) > kTol) fail_geom("axes 4 and 5 do not intersect");
  if (line_distance(W, p[5], u[5]) > kTol) fail_geom("axis 6 does not pass through the wrist centre");

  P.sign[0] = 1;
  P.offset_rad[0] = 0.0;
  P.sign[1] = 1;
  P.sign[2] = dirB(u[2]).y() > 0 ? 1 : -1;
  const Eigen::Vector3d P2 = inB(p[1]), P3 = inB(p[2]), WB = inB(W);
  P.a1 = P2.x();
  P.c1 = P2.z();
  const double dx2 = P3.x() - P.a1, dz2 = P3.z() - P.c1;
  P.c2 = std::hypot(dx2, dz2);
  P.offset_rad[1] = std::atan2(dx2, dz2);
  P.b = WB.y();

  // Forearm: axis 4 lies in the arm plane; its direction fixes theta2 + theta3 at q = 0.
  Eigen::Vector3d v4 = dirB(u[3]);
  if (std::abs(v4.y()) > kTol) fail_geom("axis 4 is not perpendicular to axes 2 and 3");
  const Eigen::Vector2d d(WB.x() - P3.x(), WB.z() - P3.z());
  P.sign[3] = (d.x() * v4.x() + d.y() * v4.z() >= 0.0) ? 1 : -1;
  v4 *= P.sign[3];
  const double t23 = std::atan2(v4.x(), v4.z());
  P.c3 = d.x() * v4.x() + d.y() * v4.z();
  P.a2 = d.x() * std::cos(t23) - d.y() * std::sin(t23);
  P.offset_rad[2] = t23 - P.offset_rad[1];

  // Wrist angles at q = 0.
  derive_wrist(P, t23, dirB(u[4]), dirB(u[5]), inB(T_base_flange0.translation()), WB, source);

  P.T_E_flange = Pose::Identity();
  const Pose T_B_E0 = ortho_parallel_forward(P, P.offset_rad);
  P.T_E_flange = T_B_E0.inverse() * T_B_base * T_base_flange0;
  return P;
}

DerivationReport verify_params(const ArmModel::Impl& arm, const OrthoParallelParams& P, int samples) {
  DerivationReport r;
  std::mt19937_64 rng(20140101);
  for (int n = 0; n < samples; ++n) {
    Joints q;
    for (int i = 0; i < 6; ++i) {
      std::uniform_real_distribution<double> U(arm.limits.lower_rad[i], arm.limits.upper_rad[i]);
      q[i] = n == 0 ? 0.0 : U(rng);
    }
    Joints theta;
    for (int i = 0; i < 6; ++i) theta[i] = P.sign[static_cast<std::size_t>(i)] * q[i] + P.offset_rad[i];
    const Pose a = arm.chain(q);
    const Pose b = P.T_base_B * ortho_parallel_forward(P, theta) * P.T_E_flange;
    r.max_position_error_m = std::max(r.max_position_error_m, (a.translation() - b.translation()).norm());
    r.max_rotation_error_rad = std::max(r.max_rotation_error_rad, geometry::rotation_angle(a, b));
    ++r.samples;
  }
  return r;
}

}  // namespace detail

IkSolutions ArmModel::inverse(const Pose& T_world_sensor, const Joints* seed) const {
  if (!geometry::is_finite(T_world_sensor)) {
    IkSolutions out;
    out.status = IkStatus::kInvalidPose;
    return out;
  }
  return inverse_flange(T_world_sensor * impl_->mount.T_flange_sensor.inverse(), seed);
}

namespace {

/// The wrist at theta5 = 0 (or pi), where only theta4 +- theta6 is determined: theta4 is given.
void singular_wrist(const Eigen::Matrix3d& M, double theta4, double& t4, double& t5, double& t6) {
  t4 = theta4;
  if (M(2, 2) > 0.0) {
    t5 = 0.0;
    t6 = std::atan2(M(1, 0), M(0, 0)) - t4;
  } else {
    t5 = kPi;
    t6 = t4 - std::atan2(-M(1, 0), -M(0, 0));
  }
}

/// Branches `first` and `first` + 1: the wrist's two solutions for theta1..3 given the flange's
/// orientation `RE` (at a wrist singularity theta4 is `seed_theta4`, the seed's or 0).
void wrist_branches(int first, double t1, double t2, double t3, const Eigen::Matrix3d& RE, double seed_theta4,
                    std::array<Joints, 8>& theta, std::array<bool, 8>& valid, std::uint8_t& singular) {
  const Eigen::Matrix3d M = (rot_z(t1) * rot_y(t2 + t3)).transpose() * RE;
  const double s5 = std::hypot(M(0, 2), M(1, 2));
  double t4, t5, t6;
  if (s5 < 1e-12) {
    // theta5 = 0 (or pi): only theta4 +- theta6 is determined; keep the seed's theta4.
    singular |= kWristSingular;
    singular_wrist(M, seed_theta4, t4, t5, t6);
  } else {
    t5 = std::atan2(s5, M(2, 2));
    t4 = std::atan2(M(1, 2), M(0, 2));
    t6 = std::atan2(M(2, 1), -M(2, 0));
  }
  for (int wr = 0; wr < 2; ++wr) {
    const int branch = first + wr;
    Joints& t = theta[static_cast<std::size_t>(branch)];
    t << t1, t2, t3, wr == 0 ? t4 : t4 + kPi, wr == 0 ? t5 : -t5, wr == 0 ? t6 : t6 + kPi;
    valid[static_cast<std::size_t>(branch)] = t.allFinite();
  }
}

/// The joints of angles `t` within the limits, each the representative nearest the seed (or the
/// middle of its range) among q + 2 pi n; false when a joint has none within its limits.
bool joints_in_limits(const Joints& t, const OrthoParallelParams& P, const JointLimits& L, const Joints* seed,
                      Joints& q) {
  for (int i = 0; i < 6; ++i) {
    const double qi = P.sign[static_cast<std::size_t>(i)] * (t[i] - P.offset_rad[i]);
    const double lo = L.lower_rad[i], hi = L.upper_rad[i];
    const double ref = std::clamp(seed ? (*seed)[i] : 0.5 * (lo + hi), lo, hi);
    const double n0 = std::round((ref - qi) / kTwoPi);
    double best = 0.0, best_d = std::numeric_limits<double>::infinity();
    for (int dn = -1; dn <= 1; ++dn) {
      const double c = qi + (n0 + dn) * kTwoPi;
      if (c < lo - 1e-9 || c > hi + 1e-9) continue;
      if (std::abs(c - ref) < best_d) {
        best_d = std::abs(c - ref);
        best = c;
      }
    }
    if (!std::isfinite(best_d)) return false;
    q[i] = best;
  }
  return true;
}

}  // namespace

IkSolutions ArmModel::inverse_flange(const Pose& T_world_flange, const Joints* seed) const {
  IkSolutions out;
  if (!geometry::is_finite(T_world_flange) || !geometry::is_rigid(T_world_flange, 1e-6)) {
    out.status = IkStatus::kInvalidPose;
    return out;
  }
  const OrthoParallelParams& P = impl_->params;
  const JointLimits& L = impl_->limits;
  const Pose T_B_E = P.T_base_B.inverse() * impl_->T_world_base.inverse() * T_world_flange * P.T_E_flange.inverse();
  const Eigen::Matrix3d RE = T_B_E.linear();
  const Eigen::Vector3d C = T_B_E.translation() - P.c4 * RE.col(2);

  auto theta_of = [&](int i, double q) { return P.sign[static_cast<std::size_t>(i)] * q + P.offset_rad[i]; };
  const double k = std::hypot(P.a2, P.c3);
  const double psi3 = std::atan2(P.a2, P.c3);
  if (!(P.c2 > 0.0) || !(k > 0.0)) {
    out.status = IkStatus::kUnreachable;
    return out;
  }

  // Shoulder: the wrist centre seen from axis 1.
  const double rho2 = C.x() * C.x() + C.y() * C.y();
  double r2 = rho2 - P.b * P.b;
  const double reach_tol = 1e-12 * std::max(1.0, rho2);
  if (r2 < -reach_tol) {
    out.status = IkStatus::kUnreachable;
    return out;
  }
  r2 = std::max(r2, 0.0);
  const double root = std::sqrt(r2);
  double phi = std::atan2(C.y(), C.x());
  if (std::sqrt(rho2) < 1e-10) {
    // Wrist centre on axis 1 (b = 0): theta1 is free; keep the seed's.
    out.singular |= kShoulderSingular;
    phi = seed ? theta_of(0, (*seed)[0]) : 0.0;
  }

  std::array<Joints, 8> theta{};
  std::array<bool, 8> valid{};
  for (int sh = 0; sh < 2; ++sh) {
    const double cx1 = sh == 0 ? root : -root;
    const double t1 = (out.singular & kShoulderSingular) ? phi + (sh == 0 ? 0.0 : kPi) : phi - std::atan2(P.b, cx1);
    const double nx = (out.singular & kShoulderSingular) ? -P.a1 : cx1 - P.a1;
    const double nz = C.z() - P.c1;
    const double s2 = nx * nx + nz * nz;
    double D = (s2 - P.c2 * P.c2 - k * k) / (2.0 * P.c2 * k);
    if (!std::isfinite(D) || std::abs(D) > 1.0 + 1e-12) continue;
    D = std::clamp(D, -1.0, 1.0);
    const double sg = std::sqrt(std::max(0.0, 1.0 - D * D));
    if (1.0 - std::abs(D) < 1e-12) out.singular |= kElbowSingular;
    const double alpha = std::atan2(nx, nz);
    for (int el = 0; el < 2; ++el) {
      const double sgn = el == 0 ? sg : -sg;
      const double gamma = std::atan2(sgn, D);
      const double t3 = gamma - psi3;
      const double t2 = alpha - std::atan2(k * sgn, P.c2 + k * D);
      wrist_branches(sh * 4 + el * 2, t1, t2, t3, RE, seed ? theta_of(3, (*seed)[3]) : 0.0, theta, valid, out.singular);
    }
  }

  for (int branch = 0; branch < 8; ++branch) {
    if (!valid[static_cast<std::size_t>(branch)]) continue;
    ++out.reachable_branches;
    const Joints& t = theta[static_cast<std::size_t>(branch)];
    Joints q;
    if (!joints_in_limits(t, P, L, seed, q)) continue;
    bool duplicate = false;
    for (std::size_t s = 0; s < out.count && !duplicate; ++s) {
      duplicate = (out.solutions[s].q - q).cwiseAbs().maxCoeff() < 1e-10;
    }
    if (duplicate) continue;
    out.solutions[out.count++] = IkSolution{q, static_cast<std::uint8_t>(branch)};
  }
  out.status = out.count > 0 ? IkStatus::kOk : (out.reachable_branches > 0 ? IkStatus::kOutOfLimits : IkStatus::kUnreachable);
  return out;
}

std::vector<Joints> ArmModel::equivalent_configurations(const Joints& q) const {
  const JointLimits& L = impl_->limits;
  std::array<std::vector<double>, 6> options;
  for (int i = 0; i < 6; ++i) {
    if (q[i] >= L.lower_rad[i] - 1e-9 && q[i] <= L.upper_rad[i] + 1e-9) options[static_cast<std::size_t>(i)].push_back(q[i]);
    const double n_lo = std::ceil((L.lower_rad[i] - 1e-9 - q[i]) / kTwoPi);
    const double n_hi = std::floor((L.upper_rad[i] + 1e-9 - q[i]) / kTwoPi);
    for (double n = n_lo; n <= n_hi; n += 1.0) {
      if (n != 0.0) options[static_cast<std::size_t>(i)].push_back(q[i] + n * kTwoPi);
    }
    if (options[static_cast<std::size_t>(i)].empty()) return {};
  }
  std::vector<Joints> out;
  std::array<std::size_t, 6> idx{};
  while (true) {
    Joints c;
    for (int i = 0; i < 6; ++i) c[i] = options[static_cast<std::size_t>(i)][idx[static_cast<std::size_t>(i)]];
    out.push_back(c);
    int i = 5;
    while (i >= 0 && ++idx[static_cast<std::size_t>(i)] == options[static_cast<std::size_t>(i)].size()) {
      idx[static_cast<std::size_t>(i)] = 0;
      --i;
    }
    if (i < 0) break;
  }
  return out;
}

}  // namespace vantage::kinematics
