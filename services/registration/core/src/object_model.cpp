#include "vantage/registration/object_model.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <unordered_map>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "kd_index.hpp"

namespace vantage::registration {

namespace {

constexpr char kMagic[8] = {'V', 'R', 'E', 'G', 'M', 'D', 'L', '1'};
constexpr std::int64_t kKeyBits = 21;
constexpr std::int64_t kKeyMax = (std::int64_t{1} << kKeyBits) - 1;

}  // namespace

Expected<void> ModelSettings::validate() const {
  if (!roi.valid()) return fail(ErrorCode::kInvalidArgument, "roi: min must be finite and below max");
  if (!(voxel_m >= 1e-4 && voxel_m <= 0.1)) return fail(ErrorCode::kInvalidArgument, "voxel_m must be in [0.0001, 0.1]");
  if (!(normal_radius_m >= voxel_m && normal_radius_m <= 0.2))
    return fail(ErrorCode::kInvalidArgument, "normal_radius_m must be in [voxel_m, 0.2]");
  if (!(boundary_offset_fraction > 0.0 && boundary_offset_fraction <= 1.0))
    return fail(ErrorCode::kInvalidArgument, "boundary_offset_fraction must be in (0, 1]");
  if (min_normal_neighbours < 3) return fail(ErrorCode::kInvalidArgument, "min_normal_neighbours must be >= 3");
  const Eigen::Vector3d cells = (roi.max_m - roi.min_m) / voxel_m;
  if ((cells.array() >= static_cast<double>(kKeyMax)).any())
    return fail(ErrorCode::kInvalidArgument, "roi too large for voxel_m (more than 2^21 voxels per axis)");
  return {};
}

struct ObjectModel::Index {
  std::unordered_map<std::uint64_t, std::uint32_t> voxel_to_id;
  KdCloud raw;  // raw voxel centroids, indexed by id: neighbourhoods for the surface fit
  std::unique_ptr<KdTree> tree;
  KdCloud surface;  // fitted positions, indexed by id: correspondences (a thin sheet, unlike the
  std::unique_ptr<KdTree> surface_tree;  // raw centroids, which spread across the range noise)
};

ObjectModel::ObjectModel(const ModelSettings& settings) : settings_(settings), index_(std::make_unique<Index>()) {
  if (auto ok = settings_.validate(); !ok) throw ConfigError("registration model settings: " + ok.error().message);
}
ObjectModel::~ObjectModel() = default;
ObjectModel::ObjectModel(ObjectModel&&) noexcept = default;
ObjectModel& ObjectModel::operator=(ObjectModel&&) noexcept = default;

const ModelUpdate& ObjectModel::fuse(std::span<const Eigen::Vector3f> points_world,
                                     const Eigen::Vector3d& sensor_origin_m) {
  const double inv_voxel = 1.0 / settings_.voxel_m;
  std::vector<std::uint32_t> touched;
  touched.reserve(points_world.size());
  const std::size_t old_size = points_.size();
  std::vector<std::uint8_t> seen(points_.size(), 0);
  for (const Eigen::Vector3f& pf : points_world) {
    const Eigen::Vector3d p = pf.cast<double>();
    if (!p.allFinite() || !settings_.roi.contains(p)) continue;
    const Eigen::Vector3d cell = ((p - settings_.roi.min_m) * inv_voxel).array().floor();
    const auto kx = static_cast<std::uint64_t>(cell.x());
    const auto ky = static_cast<std::uint64_t>(cell.y());
    const auto kz = static_cast<std::uint64_t>(cell.z());
    const std::uint64_t key = (kx << (2 * kKeyBits)) | (ky << kKeyBits) | kz;
    auto [it, inserted] = index_->voxel_to_id.try_emplace(key, static_cast<std::uint32_t>(points_.size()));
    const std::uint32_t id = it->second;
    if (inserted) {
      ModelPoint mp;
      mp.id = id;
      points_.push_back(mp);
      sum_m_.emplace_back(Eigen::Vector3d::Zero());
      view_sum_.emplace_back(Eigen::Vector3f::Zero());
      seen.push_back(0);
    }
    sum_m_[id] += p;
    const Eigen::Vector3d to_sensor = sensor_origin_m - p;
    const double len = to_sensor.norm();
    if (len > 0.0) view_sum_[id] += (to_sensor / len).cast<float>();
    points_[id].observations += 1;
    if (!seen[id]) {
      seen[id] = 1;
      touched.push_back(id);
    }
  }

  last_update_ = ModelUpdate{};
  last_update_.base_version = version_;
  last_update_.new_version = ++version_;
  last_update_.created = points_.size() - old_size;
  if (!touched.empty()) {
    rebuild_index();
    refresh_surface(touched);
  }
  return last_update_;
}

void ObjectModel::rebuild_index() {
  auto& raw = index_->raw.points;
  raw.resize(points_.size());
  for (std::size_t i = 0; i < points_.size(); ++i)
    raw[i] = (sum_m_[i] / static_cast<double>(points_[i].observations)).cast<float>();
  index_->tree = std::make_unique<KdTree>(3, index_->raw, nanoflann::KDTreeSingleIndexAdaptorParams(16));
}

namespace {

/// Moving least squares of order 2 in the PCA frame (t1, t2 = normal x t1, normal) about `p`:
/// w(u, v) = a + b u + c v + d u^2 + e uv + f v^2. The point moves along the normal onto the
/// fitted surface (p + a n), the normal follows the fitted gradient. A plane would pull points on
/// curved parts inwards by the sagitta (~1 mm for a 10 mm radius on a 3 cm curvature), which
/// biases the alignment. False when the fit is unusable (the caller keeps the plane).
bool fit_quadric(const std::vector<Eigen::Vector3f>& raw, const std::vector<ModelPoint>& points,
                 const std::vector<std::pair<std::uint32_t, float>>& found, const Eigen::Vector3d& p,
                 const Eigen::Vector3d& normal, const Eigen::Vector3d& t1, double radius_m, float radius_sq,
                 ModelPoint& mp) {
  const Eigen::Vector3d t2 = normal.cross(t1);
  Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> rhs = Eigen::Matrix<double, 6, 1>::Zero();
  for (const auto& f : found) {
    const Eigen::Vector3d d = raw[f.first].cast<double>() - p;
    const double u = d.dot(t1) / radius_m, v = d.dot(t2) / radius_m;
    const double q = 1.0 - static_cast<double>(f.second) / radius_sq;
    const double w = points[f.first].observations * q * q;
    Eigen::Matrix<double, 6, 1> b;
    b << 1.0, u, v, u * u, u * v, v * v;
    A.noalias() += w * b * b.transpose();
    rhs.noalias() += (w * d.dot(normal)) * b;
  }
  A.diagonal().array() += 1e-9 * A(0, 0);
  Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(A);
  const Eigen::Matrix<double, 6, 1> c = ldlt.solve(rhs);
  if (ldlt.info() != Eigen::Success || !c.allFinite() || std::abs(c(0)) > radius_m) return false;
  mp.position_m = (p + c(0) * normal).cast<float>();
  Eigen::Vector3d fitted = normal - (c(1) * t1 + c(2) * t2) / radius_m;
  mp.normal = fitted.normalized().cast<float>();
  return true;
}

}  // namespace

void ObjectModel::refresh_surface(std::span<const std::uint32_t> touched) {
  // A touched voxel changes the plane of every point within the normal radius of it.
  const auto& raw = index_->raw.points;
  const float radius_sq = static_cast<float>(settings_.normal_radius_m * settings_.normal_radius_m);
  std::vector<std::uint8_t> dirty(points_.size(), 0);
  for (std::uint32_t id : touched) dirty[id] = 1;
  {
    std::vector<std::pair<std::uint32_t, float>> found;
    for (std::uint32_t id : touched) {
      found.clear();
      index_->tree->radiusSearch(raw[id].data(), radius_sq, found, nanoflann::SearchParams(32, 0.0f, false));
      for (const auto& f : found) dirty[f.first] = 1;
    }
  }
  std::vector<std::uint32_t> ids;
  for (std::uint32_t i = 0; i < dirty.size(); ++i)
    if (dirty[i]) ids.push_back(i);

  const int n = static_cast<int>(ids.size());
  const double boundary_offset_m = settings_.boundary_offset_fraction * settings_.normal_radius_m;
#pragma omp parallel num_threads(std::max(settings_.threads, 1))
  {
    std::vector<std::pair<std::uint32_t, float>> found;
#pragma omp for schedule(dynamic, 256)
    for (int k = 0; k < n; ++k) {
      const std::uint32_t id = ids[static_cast<std::size_t>(k)];
      found.clear();
      index_->tree->radiusSearch(raw[id].data(), radius_sq, found, nanoflann::SearchParams(32, 0.0f, false));
      // Neighbours seen only from the opposite side belong to the other face of a thin part.
      const Eigen::Vector3f view = view_sum_[id];
      std::erase_if(found, [&](const auto& f) { return view_sum_[f.first].dot(view) <= 0.0f; });
      ModelPoint& mp = points_[id];
      mp.position_m = raw[id];
      mp.boundary = true;
      if (static_cast<int>(found.size()) < settings_.min_normal_neighbours) {
        mp.normal.setZero();
        continue;
      }
      // Weighted PCA around the neighbourhood mean; weights = observation counts.
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      double wsum = 0.0;
      for (const auto& f : found) {
        const double w = points_[f.first].observations;
        mean += w * raw[f.first].cast<double>();
        wsum += w;
      }
      mean /= wsum;
      Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
      for (const auto& f : found) {
        const Eigen::Vector3d d = raw[f.first].cast<double>() - mean;
        cov += points_[f.first].observations * d * d.transpose();
      }
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
      Eigen::Vector3d normal = es.eigenvectors().col(0);
      if (normal.dot(view_sum_[id].cast<double>()) < 0.0) normal = -normal;
      const Eigen::Vector3d p = raw[id].cast<double>();
      const Eigen::Vector3d off = mean - p;
      mp.boundary = (off - normal.dot(off) * normal).norm() > boundary_offset_m;
      mp.normal = normal.cast<float>();
      if (!settings_.project_to_surface) continue;
      if (!fit_quadric(raw, points_, found, p, normal, es.eigenvectors().col(2), settings_.normal_radius_m,
                       radius_sq, mp)) {
        mp.position_m = (p - normal.dot(p - mean) * normal).cast<float>();  // plane fallback
      }
    }
  }
  index_->surface.points.resize(points_.size());
  for (std::size_t i = 0; i < points_.size(); ++i) index_->surface.points[i] = points_[i].position_m;
  index_->surface_tree =
      std::make_unique<KdTree>(3, index_->surface, nanoflann::KDTreeSingleIndexAdaptorParams(16));
  last_update_.changed.reserve(ids.size());
  for (std::uint32_t id : ids) last_update_.changed.push_back(points_[id]);
}

bool ObjectModel::nearest(const Eigen::Vector3f& query_m, float max_distance_m, Neighbour& out) const {
  if (!index_->surface_tree || points_.empty()) return false;
  std::uint32_t idx = 0;
  float dist_sq = max_distance_m * max_distance_m;
  nanoflann::KNNResultSet<float, std::uint32_t> result(1);
  result.init(&idx, &dist_sq);
  dist_sq = max_distance_m * max_distance_m;  // init() sets it to +max; a bound prunes the search
  index_->surface_tree->findNeighbors(result, query_m.data(), nanoflann::SearchParams());
  if (result.size() == 0) return false;
  out.id = idx;
  out.distance_sq_m2 = dist_sq;
  return true;
}

Expected<void> ObjectModel::save(const std::filesystem::path& file) const {
  const std::filesystem::path tmp = file.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) return fail(ErrorCode::kIoError, "cannot write " + tmp.string());
    out.write(kMagic, sizeof(kMagic));
    const std::uint64_t count = points_.size();
    out.write(reinterpret_cast<const char*>(&version_), sizeof(version_));
    out.write(reinterpret_cast<const char*>(&settings_.voxel_m), sizeof(double));
    out.write(reinterpret_cast<const char*>(settings_.roi.min_m.data()), 3 * sizeof(double));
    out.write(reinterpret_cast<const char*>(&count), sizeof(count));
    for (std::size_t i = 0; i < points_.size(); ++i) {
      out.write(reinterpret_cast<const char*>(sum_m_[i].data()), 3 * sizeof(double));
      out.write(reinterpret_cast<const char*>(view_sum_[i].data()), 3 * sizeof(float));
      out.write(reinterpret_cast<const char*>(&points_[i].observations), sizeof(std::uint32_t));
    }
    if (!out) return fail(ErrorCode::kIoError, "write failed: " + tmp.string());
  }
  std::error_code ec;
  std::filesystem::rename(tmp, file, ec);  // atomic: a crash mid-save keeps the previous file
  if (ec) return fail(ErrorCode::kIoError, "rename " + tmp.string() + ": " + ec.message());
  return {};
}

Expected<ObjectModel> ObjectModel::load(const std::filesystem::path& file, const ModelSettings& settings) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return fail(ErrorCode::kNotFound, "cannot open " + file.string());
  char magic[8];
  in.read(magic, sizeof(magic));
  if (!in || std::memcmp(magic, kMagic, sizeof(kMagic)) != 0)
    return fail(ErrorCode::kInvalidArgument, file.string() + ": not a registration model file");
  std::uint64_t version = 0, count = 0;
  double voxel = 0.0;
  Eigen::Vector3d roi_min;
  in.read(reinterpret_cast<char*>(&version), sizeof(version));
  in.read(reinterpret_cast<char*>(&voxel), sizeof(voxel));
  in.read(reinterpret_cast<char*>(roi_min.data()), 3 * sizeof(double));
  in.read(reinterpret_cast<char*>(&count), sizeof(count));
  if (!in) return fail(ErrorCode::kIoError, file.string() + ": truncated header");
  if (voxel != settings.voxel_m || roi_min != settings.roi.min_m)
    return fail(ErrorCode::kInvalidArgument, file.string() + ": saved with another voxel size or ROI");
  if (count > (std::uint64_t{1} << 31)) return fail(ErrorCode::kInvalidArgument, file.string() + ": bad point count");
  ObjectModel model(settings);
  const double inv_voxel = 1.0 / settings.voxel_m;
  model.points_.reserve(count);
  model.sum_m_.reserve(count);
  model.view_sum_.reserve(count);
  for (std::uint64_t i = 0; i < count; ++i) {
    Eigen::Vector3d sum;
    Eigen::Vector3f view;
    std::uint32_t obs = 0;
    in.read(reinterpret_cast<char*>(sum.data()), 3 * sizeof(double));
    in.read(reinterpret_cast<char*>(view.data()), 3 * sizeof(float));
    in.read(reinterpret_cast<char*>(&obs), sizeof(std::uint32_t));
    if (!in) return fail(ErrorCode::kIoError, file.string() + ": truncated at point " + std::to_string(i));
    const Eigen::Vector3d centroid = sum / static_cast<double>(obs);
    if (obs == 0 || !centroid.allFinite() || !view.allFinite() || !settings.roi.contains(centroid))
      return fail(ErrorCode::kInvalidArgument, file.string() + ": bad point " + std::to_string(i));
    const Eigen::Vector3d cell = ((centroid - settings.roi.min_m) * inv_voxel).array().floor();
    const std::uint64_t key = (static_cast<std::uint64_t>(cell.x()) << (2 * kKeyBits)) |
                              (static_cast<std::uint64_t>(cell.y()) << kKeyBits) | static_cast<std::uint64_t>(cell.z());
    if (!model.index_->voxel_to_id.try_emplace(key, static_cast<std::uint32_t>(i)).second)
      return fail(ErrorCode::kInvalidArgument, file.string() + ": point " + std::to_string(i) + " duplicates a voxel");
    ModelPoint mp;
    mp.id = static_cast<std::uint32_t>(i);
    mp.observations = obs;
    model.points_.push_back(mp);
    model.sum_m_.push_back(sum);
    model.view_sum_.push_back(view);
  }
  model.version_ = version;
  model.last_update_ = ModelUpdate{version, version, {}, 0};
  if (!model.points_.empty()) {
    model.rebuild_index();
    std::vector<std::uint32_t> all(model.points_.size());
    for (std::uint32_t i = 0; i < all.size(); ++i) all[i] = i;
    model.refresh_surface(all);
  }
  model.last_update_.changed.clear();  // nothing changed relative to the saved version
  return model;
}

std::vector<ModelPoint> without_outliers(std::span<const ModelPoint> points, const OutlierSettings& settings,
                                         std::size_t* removed) {
  // A hash grid of radius_m cells: a point's neighbours within radius_m lie in its 27 cells.
  const double inv = 1.0 / settings.radius_m;
  const auto cell_of = [inv](const Eigen::Vector3f& p) -> Eigen::Vector3i {
    return (p.cast<double>() * inv).array().floor().cast<int>();
  };
  const auto pack = [](const Eigen::Vector3i& k) {
    return (static_cast<std::uint64_t>(k.x() + (1 << 20)) << 42) ^ (static_cast<std::uint64_t>(k.y() + (1 << 20)) << 21) ^
           static_cast<std::uint64_t>(k.z() + (1 << 20));
  };
  std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> grid;
  for (std::uint32_t i = 0; i < points.size(); ++i) grid[pack(cell_of(points[i].position_m))].push_back(i);
  const float r2 = static_cast<float>(settings.radius_m * settings.radius_m);
  std::vector<ModelPoint> kept;
  kept.reserve(points.size());
  for (std::uint32_t i = 0; i < points.size(); ++i) {
    const ModelPoint& p = points[i];
    std::size_t neighbours = 0;
    if (p.observations <= settings.max_observations) {
      const Eigen::Vector3i c = cell_of(p.position_m);
      for (int dz = -1; dz <= 1 && neighbours < settings.min_neighbours; ++dz)
        for (int dy = -1; dy <= 1 && neighbours < settings.min_neighbours; ++dy)
          for (int dx = -1; dx <= 1 && neighbours < settings.min_neighbours; ++dx) {
            const auto it = grid.find(pack(c + Eigen::Vector3i(dx, dy, dz)));
            if (it == grid.end()) continue;
            for (const std::uint32_t j : it->second)
              neighbours += j != i && (points[j].position_m - p.position_m).squaredNorm() <= r2;
          }
      if (neighbours < settings.min_neighbours) continue;
    }
    kept.push_back(p);
  }
  if (removed) *removed = points.size() - kept.size();
  return kept;
}

}  // namespace vantage::registration
