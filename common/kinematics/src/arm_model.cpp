#include "vantage/kinematics/arm_model.hpp"

#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <numbers>
#include <random>
#include <sstream>

#include "arm_model_impl.hpp"
#include "shapes.hpp"

namespace vantage::kinematics {

using geometry::Pose;

namespace {

Pose to_pose(const urdf::Pose& p) {
  Pose T = Pose::Identity();
  T.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  T.linear() = Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z).normalized().toRotationMatrix();
  return T;
}

bool is_moving(const urdf::Joint& j) { return j.type == urdf::Joint::REVOLUTE || j.type == urdf::Joint::CONTINUOUS; }

int count_moving(const urdf::ModelInterface& model, const urdf::Link& link) {
  int n = 0;
  for (const auto& j : link.child_joints) {
    if (is_moving(*j)) ++n;
    if (auto child = model.getLink(j->child_link_name)) n += count_moving(model, *child);
  }
  return n;
}

std::filesystem::path resolve_mesh(const std::string& filename, const std::filesystem::path& root) {
  std::string f = filename;
  if (f.rfind("file://", 0) == 0) return std::filesystem::path(f.substr(7));
  if (f.rfind("package://", 0) == 0) {
    // package://<pkg>/<rest>: the package is the URDF's folder.
    f = f.substr(10);
    const auto slash = f.find('/');
    f = slash == std::string::npos ? f : f.substr(slash + 1);
  }
  const std::filesystem::path p(f);
  return p.is_absolute() ? p : root / p;
}

geometry::TriangleMesh link_geometry(const urdf::Link& link, const std::filesystem::path& mesh_root,
                                     const std::string& source) {
  geometry::TriangleMesh out;
  std::vector<urdf::CollisionSharedPtr> collisions = link.collision_array;
  if (collisions.empty() && link.collision) collisions.push_back(link.collision);
  for (const auto& c : collisions) {
    if (!c || !c->geometry) continue;
    geometry::TriangleMesh m;
    switch (c->geometry->type) {
      case urdf::Geometry::BOX: {
        const auto& b = static_cast<const urdf::Box&>(*c->geometry);
        m = detail::box_mesh(0.5 * Eigen::Vector3d(b.dim.x, b.dim.y, b.dim.z));
        break;
      }
      case urdf::Geometry::CYLINDER: {
        const auto& cy = static_cast<const urdf::Cylinder&>(*c->geometry);
        m = detail::cylinder_mesh(cy.radius, cy.length);
        break;
      }
      case urdf::Geometry::SPHERE:
        m = detail::sphere_mesh(static_cast<const urdf::Sphere&>(*c->geometry).radius);
        break;
      case urdf::Geometry::MESH: {
        const auto& me = static_cast<const urdf::Mesh&>(*c->geometry);
        const auto file = resolve_mesh(me.filename, mesh_root);
        auto loaded = detail::load_mesh_file(file, Eigen::Vector3d(me.scale.x, me.scale.y, me.scale.z));
        if (!loaded) throw ConfigError(source + ": link '" + link.name + "': " + loaded.error().message);
        m = std::move(*loaded);
        break;
      }
    }
    out.append(m.transformed(to_pose(c->origin)));
  }
  return out;
}

}  // namespace

std::string_view to_string(IkStatus status) {
  switch (status) {
    case IkStatus::kOk: return "ok";
    case IkStatus::kUnreachable: return "unreachable";
    case IkStatus::kOutOfLimits: return "out of joint limits";
    case IkStatus::kInvalidPose: return "invalid pose";
  }
  return "unknown";
}

double angle_distance(double a, double b) {
  const double d = std::remainder(a - b, 2.0 * std::numbers::pi);
  return std::abs(d);
}

void ArmModel::Impl::prepare() {
  for (std::size_t j = 0; j < 6; ++j) {
    fixed_R[j] = T_parent_joint[j].linear();
    fixed_t[j] = T_parent_joint[j].translation();
    fixed_identity[j] = (fixed_R[j] - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() == 0.0;
    axis_index[j] = -1;
    for (int k = 0; k < 3; ++k) {
      if (std::abs(std::abs(axis[j][k]) - 1.0) < 1e-15) {
        axis_index[j] = k;
        axis_sign[j] = axis[j][k] > 0 ? 1.0 : -1.0;
      }
    }
  }
}

void ArmModel::Impl::step(int j, double q, Eigen::Matrix3d& R, Eigen::Vector3d& p) const {
  const auto ji = static_cast<std::size_t>(j);
  p += R * fixed_t[ji];
  if (!fixed_identity[ji]) R = R * fixed_R[ji];
  const int k = axis_index[ji];
  if (k >= 0) {
    // Rotation about a coordinate axis only mixes the other two columns.
    const double c = std::cos(q), s = axis_sign[ji] * std::sin(q);
    const int a = (k + 1) % 3, b = (k + 2) % 3;
    const Eigen::Vector3d ca = R.col(a), cb = R.col(b);
    R.col(a) = c * ca + s * cb;
    R.col(b) = c * cb - s * ca;
  } else {
    R = R * Eigen::AngleAxisd(q, axis[ji]).toRotationMatrix();
  }
}

Pose ArmModel::Impl::chain(const Joints& q) const {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  for (int i = 0; i < 6; ++i) step(i, q[i], R, p);
  Pose T = Pose::Identity();
  T.linear() = R;
  T.translation() = p;
  return T;
}

void ArmModel::Impl::update_sensor_shape() {
  geometry::TriangleMesh body = detail::box_mesh(mount.body_half_extents_m);
  Pose T_sensor_body = Pose::Identity();
  T_sensor_body.translation() = mount.body_center_sensor_m;
  // Stored in the sensor frame, like every other shape in its own frame.
  shapes[kSensorFrame].mesh = body.transformed(T_sensor_body);
}

ArmModel::ArmModel(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
ArmModel::ArmModel(const ArmModel& o) : impl_(std::make_unique<Impl>(*o.impl_)) {}
ArmModel::ArmModel(ArmModel&&) noexcept = default;
ArmModel& ArmModel::operator=(const ArmModel& o) {
  if (this != &o) impl_ = std::make_unique<Impl>(*o.impl_);
  return *this;
}
ArmModel& ArmModel::operator=(ArmModel&&) noexcept = default;
ArmModel::~ArmModel() = default;

ArmModel ArmModel::from_urdf(const std::filesystem::path& urdf_file, const Pose& T_world_base,
                             std::optional<SensorMount> mount, const UrdfOptions& options) {
  std::ifstream in(urdf_file);
  if (!in) throw ConfigError(urdf_file.string() + ": cannot open URDF file");
  std::stringstream ss;
  ss << in.rdbuf();
  return from_urdf_string(ss.str(), urdf_file.parent_path(), T_world_base, std::move(mount), options, urdf_file.string());
}

namespace {

/// Joint `j` of the arm from the revolute URDF joint `joint`, whose parent link lies at
/// `T_frame_link` in frame j: its origin, unit axis, name and limits (a continuous one: +-2 pi).
void take_revolute_joint(const urdf::Joint& joint, const Pose& T_frame_link, int j, ArmModel::Impl& impl,
                         const std::string& source) {
  impl.T_parent_joint[j] = T_frame_link * to_pose(joint.parent_to_joint_origin_transform);
  Eigen::Vector3d axis(joint.axis.x, joint.axis.y, joint.axis.z);
  if (!(axis.norm() > 1e-9)) throw ConfigError(source + ": joint '" + joint.name + "' has a zero axis");
  impl.axis[j] = axis.normalized();
  impl.joint_names[j] = joint.name;
  if (joint.type == urdf::Joint::CONTINUOUS) {
    impl.limits.lower_rad[j] = -2.0 * std::numbers::pi;
    impl.limits.upper_rad[j] = 2.0 * std::numbers::pi;
    impl.limits.max_velocity_rad_s[j] = joint.limits && joint.limits->velocity > 0 ? joint.limits->velocity : 1.0;
  } else {
    if (!joint.limits) throw ConfigError(source + ": joint '" + joint.name + "' has no <limit>");
    impl.limits.lower_rad[j] = joint.limits->lower;
    impl.limits.upper_rad[j] = joint.limits->upper;
    impl.limits.max_velocity_rad_s[j] = joint.limits->velocity;
    if (!(joint.limits->lower < joint.limits->upper)) {
      throw ConfigError(source + ": joint '" + joint.name + "' limit lower >= upper");
    }
    if (!(joint.limits->velocity > 0.0)) {
      throw ConfigError(source + ": joint '" + joint.name + "' limit velocity must be > 0, got " +
                        std::to_string(joint.limits->velocity));
    }
  }
}


/// The next joint on the serial chain below `link`: the one leading to moving joints (or nullptr
/// at the end). A link with two such joints is not a serial arm.
const urdf::Joint* next_on_chain(const urdf::ModelInterface& model, const urdf::Link& link, const std::string& source) {
  const urdf::Joint* next = nullptr;
  int branches = 0;
  for (const auto& j : link.child_joints) {
    auto c = model.getLink(j->child_link_name);
    const int n = (is_moving(*j) ? 1 : 0) + (c ? count_moving(model, *c) : 0);
    if (n > 0) {
      ++branches;
      next = j.get();
    }
  }
  if (branches > 1) throw ConfigError(source + ": link '" + link.name + "' branches: not a serial arm");
  return next;
}

/// The home joints (0, or the middle of a range without it), then the closed-form IK's
/// parameters, checked against the chain itself.
void finish_arm(ArmModel::Impl& impl, const UrdfOptions& options, const std::string& source) {
  for (int j = 0; j < 6; ++j) {
    const double lo = impl.limits.lower_rad[j], hi = impl.limits.upper_rad[j];
    impl.home[j] = (lo <= 0.0 && hi >= 0.0) ? 0.0 : 0.5 * (lo + hi);
  }
  impl.prepare();
  impl.params = options.params ? *options.params : detail::derive_params(impl, source);
  impl.derivation = detail::verify_params(impl, impl.params, 200);
  if (impl.derivation.max_position_error_m > 1e-7 || impl.derivation.max_rotation_error_rad > 1e-7) {
    throw ConfigError(source + ": the ortho-parallel parameters do not reproduce the URDF chain (error " +
                      std::to_string(impl.derivation.max_position_error_m) + " m, " +
                      std::to_string(impl.derivation.max_rotation_error_rad) + " rad)");
  }
}

}  // namespace

ArmModel ArmModel::from_urdf_string(std::string_view xml, const std::filesystem::path& mesh_root, const Pose& T_world_base,
                                    std::optional<SensorMount> mount, const UrdfOptions& options,
                                    std::string_view source_name) {
  const std::string source(source_name);
  urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(std::string(xml));
  if (!model) throw ConfigError(source + ": not a valid URDF (urdfdom could not parse it)");
  if (!geometry::is_finite(T_world_base)) throw ConfigError(source + ": base pose is not finite");

  auto impl = std::make_unique<Impl>();
  impl->name = model->getName();
  impl->T_world_base = T_world_base;
  std::array<geometry::TriangleMesh, kNumFrames> meshes;
  std::array<std::string, 7> frame_link_names;

  // Walk the serial chain from the root. Geometry of links attached by fixed joints is merged into
  // the frame of the nearest moving link above them.
  urdf::LinkConstSharedPtr link = model->getRoot();
  Pose T_frame_link = Pose::Identity();
  int frame = 0;
  frame_link_names[0] = link->name;
  std::function<void(const urdf::Link&, const Pose&, const urdf::Joint*)> attach =
      [&](const urdf::Link& l, const Pose& T, const urdf::Joint* main_next) {
        meshes[frame].append(link_geometry(l, mesh_root, source).transformed(T));
        for (const auto& j : l.child_joints) {
          if (j.get() == main_next || is_moving(*j)) continue;
          if (j->type != urdf::Joint::FIXED) continue;
          if (auto c = model->getLink(j->child_link_name); c && count_moving(*model, *c) == 0) {
            attach(*c, T * to_pose(j->parent_to_joint_origin_transform), nullptr);
          }
        }
      };
  while (link) {
    const urdf::Joint* next = next_on_chain(*model, *link, source);
    attach(*link, T_frame_link, next);
    if (next == nullptr) break;
    if (next->type == urdf::Joint::FIXED) {
      if (frame == 0 && options.drop_root_fixed_joints) {
        // The scene's base pose replaces the root fixed joints (e.g. the KR5's y-up world joint).
        meshes[0] = {};
        T_frame_link = Pose::Identity();
      } else {
        T_frame_link = T_frame_link * to_pose(next->parent_to_joint_origin_transform);
      }
      link = model->getLink(next->child_link_name);
      if (frame == 0 && options.drop_root_fixed_joints) frame_link_names[0] = link->name;
      continue;
    }
    if (!is_moving(*next)) {
      throw ConfigError(source + ": joint '" + next->name + "' is not revolute (only 6R arms are supported)");
    }
    if (frame >= 6) throw ConfigError(source + ": more than 6 revolute joints");
    take_revolute_joint(*next, T_frame_link, frame, *impl, source);
    ++frame;
    link = model->getLink(next->child_link_name);
    frame_link_names[frame] = link->name;
    T_frame_link = Pose::Identity();
  }
  if (frame != 6) {
    throw ConfigError(source + ": the chain has " + std::to_string(frame) + " revolute joints, need 6");
  }
  for (int f = 0; f < 7; ++f) {
    impl->frame_names.push_back(frame_link_names[f]);
    impl->shapes[f].mesh = std::move(meshes[f]);
  }
  impl->frame_names.push_back("sensor");
  finish_arm(*impl, options, source);
  ArmModel arm(std::move(impl));
  arm.set_mount(mount ? *mount : arm.default_mount());
  return arm;
}

ArmModel ArmModel::builtin(std::string_view name, const Pose& T_world_base, std::optional<SensorMount> mount) {
  if (name == "kuka_kr5_sixx_r650") {
    return from_urdf(std::filesystem::path(VANTAGE_ROBOTS_DIR) / "kuka_kr5_sixx_r650" / "kr5_sixx_r650.urdf",
                     T_world_base, std::move(mount));
  }
  const std::string_view xml = detail::builtin_urdf(name);
  if (xml.empty()) {
    std::string known;
    for (const auto& n : builtin_names()) known += (known.empty() ? "" : ", ") + n;
    throw ConfigError("unknown built-in arm '" + std::string(name) + "' (known: " + known + ")");
  }
  return from_urdf_string(xml, {}, T_world_base, std::move(mount), {}, "builtin:" + std::string(name));
}

std::vector<std::string> ArmModel::builtin_names() { return {"large_6r", "kuka_kr5_sixx_r650"}; }

SensorMount ArmModel::default_mount() const {
  // The approach axis is the paper's z_E (axis 6, pointing away from the wrist centre), in the flange frame.
  const Eigen::Matrix3d R_flange_E = impl_->params.T_E_flange.linear().transpose();
  const Eigen::Vector3d z = (R_flange_E * Eigen::Vector3d::UnitZ()).normalized();
  // x: the flange axis most perpendicular to z, made orthogonal (deterministic "right").
  Eigen::Index best = 0;
  z.cwiseAbs().minCoeff(&best);
  Eigen::Vector3d x = Eigen::Vector3d::Unit(best);
  x = (x - x.dot(z) * z).normalized();
  const Eigen::Vector3d y = z.cross(x);
  SensorMount m;
  m.T_flange_sensor = Pose::Identity();
  m.T_flange_sensor.linear().col(0) = x;
  m.T_flange_sensor.linear().col(1) = y;
  m.T_flange_sensor.linear().col(2) = z;
  // The scanner's origin 8 cm beyond the flange origin along the approach axis; its body (a box)
  // fills the space from just beyond the flange link's geometry to that origin, so that it never
  // touches the wrist at home and wrist/sensor contacts stay checked.
  constexpr double kReach = 0.08;
  m.T_flange_sensor.translation() = kReach * z;
  double face = 0.0;
  for (const auto& v : impl_->shapes[6].mesh.vertices) face = std::max(face, v.cast<double>().dot(z));
  face = std::min(face + 0.001, kReach - 0.02);
  const double half_len = 0.5 * (kReach - face);
  m.body_half_extents_m = Eigen::Vector3d(0.025, 0.03, half_len);
  m.body_center_sensor_m = Eigen::Vector3d(0.0, 0.0, -half_len);
  return m;
}

const std::string& ArmModel::name() const { return impl_->name; }
const JointLimits& ArmModel::limits() const { return impl_->limits; }
void ArmModel::set_limits(const JointLimits& l) {
  for (int i = 0; i < 6; ++i) {
    if (!(l.lower_rad[i] < l.upper_rad[i]) || !(l.max_velocity_rad_s[i] > 0.0) || !std::isfinite(l.upper_rad[i]) ||
        !std::isfinite(l.lower_rad[i]) || !std::isfinite(l.max_velocity_rad_s[i])) {
      throw ConfigError(impl_->name + ": joint " + std::to_string(i + 1) + " limits invalid (lower " +
                        std::to_string(l.lower_rad[i]) + ", upper " + std::to_string(l.upper_rad[i]) + ", velocity " +
                        std::to_string(l.max_velocity_rad_s[i]) + ")");
    }
  }
  impl_->limits = l;
}
bool ArmModel::within_limits(const Joints& q, double tol) const {
  for (int i = 0; i < 6; ++i) {
    if (!std::isfinite(q[i]) || q[i] < impl_->limits.lower_rad[i] - tol || q[i] > impl_->limits.upper_rad[i] + tol) {
      return false;
    }
  }
  return true;
}
const OrthoParallelParams& ArmModel::params() const { return impl_->params; }
const DerivationReport& ArmModel::derivation() const { return impl_->derivation; }
const Pose& ArmModel::T_world_base() const { return impl_->T_world_base; }
void ArmModel::set_T_world_base(const Pose& T) { impl_->T_world_base = T; }
const SensorMount& ArmModel::mount() const { return impl_->mount; }
void ArmModel::set_mount(const SensorMount& m) {
  impl_->mount = m;
  impl_->update_sensor_shape();
}
const std::vector<std::string>& ArmModel::frame_names() const { return impl_->frame_names; }
const std::array<std::string, 6>& ArmModel::joint_names() const { return impl_->joint_names; }
const LinkShape& ArmModel::shape(int frame) const { return impl_->shapes.at(static_cast<std::size_t>(frame)); }
const Pose& ArmModel::T_parent_joint(int joint) const { return impl_->T_parent_joint.at(static_cast<std::size_t>(joint)); }
const Eigen::Vector3d& ArmModel::joint_axis(int joint) const { return impl_->axis.at(static_cast<std::size_t>(joint)); }
const Joints& ArmModel::home() const { return impl_->home; }

Pose ArmModel::forward_flange(const Joints& q) const {
  Eigen::Matrix3d R = impl_->T_world_base.linear();
  Eigen::Vector3d p = impl_->T_world_base.translation();
  for (int i = 0; i < 6; ++i) impl_->step(i, q[i], R, p);
  Pose T = Pose::Identity();
  T.linear() = R;
  T.translation() = p;
  return T;
}
Pose ArmModel::forward(const Joints& q) const { return forward_flange(q) * impl_->mount.T_flange_sensor; }

void ArmModel::link_poses(const Joints& q, std::vector<Pose>& out) const {
  FramePoses poses;
  link_poses(q, poses);
  out.assign(poses.begin(), poses.end());
}

void ArmModel::link_poses(const Joints& q, FramePoses& out) const {
  out[0] = impl_->T_world_base;
  Eigen::Matrix3d R = impl_->T_world_base.linear();
  Eigen::Vector3d p = impl_->T_world_base.translation();
  for (int i = 0; i < 6; ++i) {
    impl_->step(i, q[i], R, p);
    Pose& T = out[static_cast<std::size_t>(i) + 1];
    T.linear() = R;
    T.translation() = p;
    T.makeAffine();
  }
  out[kSensorFrame] = out[6] * impl_->mount.T_flange_sensor;
}

}  // namespace vantage::kinematics
