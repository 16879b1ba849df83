#include "vantage/sensor_sim/ray_caster.hpp"

#include <embree3/rtcore.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace vantage::sensor_sim {
namespace {

// Rigid world poses as Embree's column-major 3x4 float transform.
void to_embree(const geometry::Pose& T, float out[12]) {
  const Eigen::Matrix4d m = T.matrix();
  for (int c = 0; c < 4; ++c) {
    for (int r = 0; r < 3; ++r) out[c * 3 + r] = static_cast<float>(m(r, c));
  }
}

std::string device_error_text(RTCError e) {
  switch (e) {
    case RTC_ERROR_NONE: return "none";
    case RTC_ERROR_UNKNOWN: return "unknown";
    case RTC_ERROR_INVALID_ARGUMENT: return "invalid argument";
    case RTC_ERROR_INVALID_OPERATION: return "invalid operation";
    case RTC_ERROR_OUT_OF_MEMORY: return "out of memory";
    case RTC_ERROR_UNSUPPORTED_CPU: return "unsupported CPU";
    case RTC_ERROR_CANCELLED: return "cancelled";
  }
  return "unknown";
}

Expected<void> check_mesh(const geometry::TriangleMesh& mesh) {
  for (const auto& v : mesh.vertices) {
    if (!v.allFinite()) return fail(ErrorCode::kInvalidArgument, "mesh has a non-finite vertex");
  }
  const int n = static_cast<int>(mesh.vertices.size());
  for (const auto& t : mesh.triangles) {
    if ((t.array() < 0).any() || (t.array() >= n).any()) {
      return fail(ErrorCode::kInvalidArgument, "mesh has a triangle index out of range");
    }
  }
  return {};
}

}  // namespace

struct RayCaster::Impl {
  struct MeshEntry {
    bool dynamic = false;
    RTCScene child = nullptr;           // dynamic: its own scene (null when empty)
    unsigned instance = RTC_INVALID_GEOMETRY_ID;  // dynamic: instance in the top scene
    Eigen::Matrix3f rotation = Eigen::Matrix3f::Identity();  // dynamic: current pose rotation
    bool visible = false;
    std::size_t triangles = 0;
  };

  RTCDevice device = nullptr;
  RTCScene top = nullptr;
  RTCScene statics = nullptr;           // every static mesh, one geometry each
  unsigned statics_instance = RTC_INVALID_GEOMETRY_ID;
  std::vector<MeshEntry> meshes;
  std::vector<MeshId> static_geom_to_mesh;   // geomID in `statics` -> MeshId
  std::vector<MeshId> top_instance_to_mesh;  // instance geomID in `top` -> dynamic MeshId (-1: statics)

  Impl() {
    // One build thread: the machine is shared and our meshes build in milliseconds.
    device = rtcNewDevice("threads=1,verbose=0");
    top = rtcNewScene(device);
    rtcSetSceneFlags(top, RTC_SCENE_FLAG_DYNAMIC);
    rtcSetSceneBuildQuality(top, RTC_BUILD_QUALITY_LOW);
    statics = rtcNewScene(device);
    // Robust: watertight traversal so rays never slip through shared edges of adjacent triangles.
    rtcSetSceneFlags(statics, RTC_SCENE_FLAG_ROBUST);
    rtcSetSceneBuildQuality(statics, RTC_BUILD_QUALITY_HIGH);
    rtcCommitScene(statics);
    commit_top();
  }

  ~Impl() {
    for (auto& m : meshes) {
      if (m.child) rtcReleaseScene(m.child);
    }
    rtcReleaseScene(top);
    rtcReleaseScene(statics);
    rtcReleaseDevice(device);
  }

  Expected<void> device_status(const char* what) const {
    const RTCError e = rtcGetDeviceError(device);
    if (e != RTC_ERROR_NONE) {
      return fail(ErrorCode::kFailed, std::string("embree: ") + what + ": " + device_error_text(e));
    }
    return {};
  }

  void commit_top() {
    if (statics_instance == RTC_INVALID_GEOMETRY_ID && !static_geom_to_mesh.empty()) {
      RTCGeometry inst = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_INSTANCE);
      rtcSetGeometryInstancedScene(inst, statics);
      float xfm[12];
      to_embree(geometry::Pose::Identity(), xfm);
      rtcSetGeometryTransform(inst, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, xfm);
      rtcCommitGeometry(inst);
      statics_instance = rtcAttachGeometry(top, inst);
      rtcReleaseGeometry(inst);
      if (top_instance_to_mesh.size() <= statics_instance) top_instance_to_mesh.resize(statics_instance + 1, -1);
      top_instance_to_mesh[statics_instance] = -1;
    } else if (statics_instance != RTC_INVALID_GEOMETRY_ID) {
      // The instanced scene changed: the instance must be committed again.
      rtcCommitGeometry(rtcGetGeometry(top, statics_instance));
    }
    rtcCommitScene(top);
  }

  static RTCGeometry make_triangles(RTCDevice device, const geometry::TriangleMesh& mesh) {
    RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                          3 * sizeof(float), mesh.vertices.size()));
    for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
      v[3 * i + 0] = mesh.vertices[i].x();
      v[3 * i + 1] = mesh.vertices[i].y();
      v[3 * i + 2] = mesh.vertices[i].z();
    }
    auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                               3 * sizeof(unsigned), mesh.triangles.size()));
    for (std::size_t i = 0; i < mesh.triangles.size(); ++i) {
      for (int k = 0; k < 3; ++k) idx[3 * i + static_cast<std::size_t>(k)] = static_cast<unsigned>(mesh.triangles[i][k]);
    }
    rtcCommitGeometry(g);
    return g;
  }

  // Resolves a hit to a MeshId and a world-frame normal.
  MeshId resolve(const RTCHit& hit, Eigen::Vector3f& normal_world) const {
    const Eigen::Vector3f ng(hit.Ng_x, hit.Ng_y, hit.Ng_z);
    const unsigned inst = hit.instID[0];
    if (inst == statics_instance) {
      normal_world = ng;
      return static_geom_to_mesh[hit.geomID];
    }
    const MeshId id = top_instance_to_mesh[inst];
    // Embree reports Ng in the instanced object's frame.
    normal_world = meshes[static_cast<std::size_t>(id)].rotation * ng;
    return id;
  }
};

RayCaster::RayCaster() : impl_(std::make_unique<Impl>()) {}
RayCaster::~RayCaster() = default;
RayCaster::RayCaster(RayCaster&&) noexcept = default;
RayCaster& RayCaster::operator=(RayCaster&&) noexcept = default;

Expected<MeshId> RayCaster::add_static(const geometry::TriangleMesh& mesh_world) {
  if (auto ok = check_mesh(mesh_world); !ok) return std::unexpected(ok.error());
  const MeshId id = static_cast<MeshId>(impl_->meshes.size());
  Impl::MeshEntry entry;
  entry.triangles = mesh_world.triangles.size();
  entry.visible = true;
  if (!mesh_world.empty()) {
    RTCGeometry g = Impl::make_triangles(impl_->device, mesh_world);
    const unsigned gid = rtcAttachGeometry(impl_->statics, g);
    rtcReleaseGeometry(g);
    if (impl_->static_geom_to_mesh.size() <= gid) impl_->static_geom_to_mesh.resize(gid + 1, -1);
    impl_->static_geom_to_mesh[gid] = id;
    rtcCommitScene(impl_->statics);
    impl_->commit_top();
  }
  impl_->meshes.push_back(entry);
  if (auto ok = impl_->device_status("add_static"); !ok) return std::unexpected(ok.error());
  return id;
}

Expected<MeshId> RayCaster::add_dynamic(const geometry::TriangleMesh& mesh_local) {
  if (auto ok = check_mesh(mesh_local); !ok) return std::unexpected(ok.error());
  const MeshId id = static_cast<MeshId>(impl_->meshes.size());
  Impl::MeshEntry entry;
  entry.dynamic = true;
  entry.triangles = mesh_local.triangles.size();
  if (!mesh_local.empty()) {
    entry.child = rtcNewScene(impl_->device);
    rtcSetSceneFlags(entry.child, RTC_SCENE_FLAG_ROBUST);
    RTCGeometry g = Impl::make_triangles(impl_->device, mesh_local);
    rtcAttachGeometry(entry.child, g);
    rtcReleaseGeometry(g);
    rtcCommitScene(entry.child);
    RTCGeometry inst = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_INSTANCE);
    rtcSetGeometryInstancedScene(inst, entry.child);
    float xfm[12];
    to_embree(geometry::Pose::Identity(), xfm);
    rtcSetGeometryTransform(inst, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, xfm);
    rtcCommitGeometry(inst);
    entry.instance = rtcAttachGeometry(impl_->top, inst);
    rtcDisableGeometry(inst);  // hidden until placed
    rtcReleaseGeometry(inst);
    auto& map = impl_->top_instance_to_mesh;
    if (map.size() <= entry.instance) map.resize(entry.instance + 1, -1);
    map[entry.instance] = id;
    rtcCommitScene(impl_->top);
  }
  impl_->meshes.push_back(entry);
  if (auto ok = impl_->device_status("add_dynamic"); !ok) return std::unexpected(ok.error());
  return id;
}

Expected<void> RayCaster::set_poses(std::span<const DynamicPose> poses) {
  const int n = mesh_count();
  for (const auto& p : poses) {
    if (p.id < 0 || p.id >= n) {
      return fail(ErrorCode::kInvalidArgument, "dynamic mesh id " + std::to_string(p.id) + " does not exist");
    }
    if (!impl_->meshes[static_cast<std::size_t>(p.id)].dynamic) {
      return fail(ErrorCode::kInvalidArgument, "mesh id " + std::to_string(p.id) + " is static");
    }
    if (!geometry::is_finite(p.T_world_mesh) || !geometry::is_rigid(p.T_world_mesh, 1e-5)) {
      return fail(ErrorCode::kInvalidArgument,
                  "pose of dynamic mesh " + std::to_string(p.id) + " is not finite and rigid");
    }
  }
  std::vector<bool> placed(static_cast<std::size_t>(n), false);
  for (const auto& p : poses) placed[static_cast<std::size_t>(p.id)] = true;
  bool changed = false;
  for (std::size_t i = 0; i < impl_->meshes.size(); ++i) {
    auto& m = impl_->meshes[i];
    if (!m.dynamic || !m.child) continue;
    RTCGeometry inst = rtcGetGeometry(impl_->top, m.instance);
    if (!placed[i] && m.visible) {
      rtcDisableGeometry(inst);
      m.visible = false;
      changed = true;
    }
  }
  for (const auto& p : poses) {
    auto& m = impl_->meshes[static_cast<std::size_t>(p.id)];
    if (!m.child) continue;
    RTCGeometry inst = rtcGetGeometry(impl_->top, m.instance);
    float xfm[12];
    to_embree(p.T_world_mesh, xfm);
    rtcSetGeometryTransform(inst, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, xfm);
    rtcCommitGeometry(inst);
    m.rotation = p.T_world_mesh.linear().cast<float>();
    if (!m.visible) {
      rtcEnableGeometry(inst);
      m.visible = true;
    }
    changed = true;
  }
  if (changed) rtcCommitScene(impl_->top);
  return impl_->device_status("set_poses");
}

RayHit RayCaster::cast(const Eigen::Vector3f& origin, const Eigen::Vector3f& direction, float t_min,
                       float t_max) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rh;
  rh.ray.org_x = origin.x();
  rh.ray.org_y = origin.y();
  rh.ray.org_z = origin.z();
  rh.ray.dir_x = direction.x();
  rh.ray.dir_y = direction.y();
  rh.ray.dir_z = direction.z();
  rh.ray.tnear = t_min;
  rh.ray.tfar = t_max;
  rh.ray.time = 0.0f;
  rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->top, &context, &rh);
  RayHit out;
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return out;
  Eigen::Vector3f n;
  out.mesh = impl_->resolve(rh.hit, n);
  out.distance_m = rh.ray.tfar;
  const float len = n.norm();
  out.cos_incidence = len > 0.0f ? std::abs(n.dot(direction)) / len : 0.0f;
  return out;
}

void RayCaster::cast(const Eigen::Vector3f& origin, std::span<const Eigen::Vector3f> directions,
                     float t_min, float t_max, std::span<RayHit> out) const {
  // Coherent rays from one origin: packets of 16 traverse the BVH together.
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  const std::size_t n = std::min(directions.size(), out.size());
  alignas(64) RTCRayHit16 packet;
  alignas(64) int valid[16];
  for (std::size_t base = 0; base < n; base += 16) {
    const std::size_t count = std::min<std::size_t>(16, n - base);
    for (std::size_t k = 0; k < 16; ++k) {
      const bool on = k < count;
      valid[k] = on ? -1 : 0;
      const Eigen::Vector3f& d = on ? directions[base + k] : directions[base];
      packet.ray.org_x[k] = origin.x();
      packet.ray.org_y[k] = origin.y();
      packet.ray.org_z[k] = origin.z();
      packet.ray.dir_x[k] = d.x();
      packet.ray.dir_y[k] = d.y();
      packet.ray.dir_z[k] = d.z();
      packet.ray.tnear[k] = t_min;
      packet.ray.tfar[k] = t_max;
      packet.ray.time[k] = 0.0f;
      packet.ray.mask[k] = 0xFFFFFFFFu;
      packet.ray.id[k] = static_cast<unsigned>(k);
      packet.ray.flags[k] = 0;
      packet.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
      packet.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
    }
    rtcIntersect16(valid, impl_->top, &context, &packet);
    for (std::size_t k = 0; k < count; ++k) {
      RayHit& h = out[base + k];
      h = RayHit{};
      if (packet.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID) continue;
      RTCHit hit;
      hit.Ng_x = packet.hit.Ng_x[k];
      hit.Ng_y = packet.hit.Ng_y[k];
      hit.Ng_z = packet.hit.Ng_z[k];
      hit.geomID = packet.hit.geomID[k];
      hit.primID = packet.hit.primID[k];
      hit.instID[0] = packet.hit.instID[0][k];
      Eigen::Vector3f nrm;
      h.mesh = impl_->resolve(hit, nrm);
      h.distance_m = packet.ray.tfar[k];
      const float len = nrm.norm();
      h.cos_incidence = len > 0.0f ? std::abs(nrm.dot(directions[base + k])) / len : 0.0f;
    }
  }
}

bool RayCaster::segment_clear(const Eigen::Vector3f& a, const Eigen::Vector3f& b, float margin_m) const {
  const Eigen::Vector3f d = b - a;
  const float len = d.norm();
  if (len <= 2.0f * margin_m) return true;
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRay ray;
  ray.org_x = a.x();
  ray.org_y = a.y();
  ray.org_z = a.z();
  ray.dir_x = d.x() / len;
  ray.dir_y = d.y() / len;
  ray.dir_z = d.z() / len;
  ray.tnear = margin_m;
  ray.tfar = len - margin_m;
  ray.time = 0.0f;
  ray.mask = 0xFFFFFFFFu;
  ray.id = 0;
  ray.flags = 0;
  rtcOccluded1(impl_->top, &context, &ray);
  // Embree sets tfar to -inf when the ray is occluded.
  return ray.tfar >= 0.0f;
}

int RayCaster::count_crossings(const Eigen::Vector3f& origin, const Eigen::Vector3f& direction,
                               float t_max) const {
  int crossings = 0;
  float t = 0.0f;
  // Bounded: a degenerate mesh must not loop forever.
  for (int guard = 0; guard < 10000; ++guard) {
    const RayHit h = cast(origin, direction, t, t_max);
    if (h.mesh < 0) break;
    ++crossings;
    t = h.distance_m + 1e-5f;
  }
  return crossings;
}

int RayCaster::mesh_count() const { return static_cast<int>(impl_->meshes.size()); }

bool RayCaster::is_dynamic(MeshId id) const {
  return id >= 0 && id < mesh_count() && impl_->meshes[static_cast<std::size_t>(id)].dynamic;
}

std::size_t RayCaster::triangle_count() const {
  std::size_t n = 0;
  for (const auto& m : impl_->meshes) n += m.triangles;
  return n;
}

}  // namespace vantage::sensor_sim
