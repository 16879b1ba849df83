// PCL translation unit 2 of 2: PCL's aligners as the benchmark's reference.
#include "vantage/registration/pcl_reference.hpp"

#include <chrono>

#include <pcl/point_types.h>
#include <pcl/registration/gicp.h>
#include <pcl/registration/icp.h>

namespace vantage::registration {

namespace {

template <typename Aligner>
ReferenceResult run(Aligner& aligner, std::span<const Eigen::Vector3f> source_sensor,
                    std::span<const ModelPoint> target_world, const Eigen::Isometry3d& T_init, const ReferenceSettings& s) {
  using Cloud = pcl::PointCloud<pcl::PointXYZ>;
  auto source = std::make_shared<Cloud>();
  auto target = std::make_shared<Cloud>();
  source->reserve(source_sensor.size());
  for (const auto& p : source_sensor) source->emplace_back(p.x(), p.y(), p.z());
  target->reserve(target_world.size());
  for (const auto& p : target_world) target->emplace_back(p.position_m.x(), p.position_m.y(), p.position_m.z());
  ReferenceResult r;
  const auto t0 = std::chrono::steady_clock::now();
  aligner.setMaxCorrespondenceDistance(s.max_correspondence_m);
  aligner.setMaximumIterations(s.max_iterations);
  aligner.setTransformationEpsilon(s.transformation_epsilon);
  aligner.setEuclideanFitnessEpsilon(s.fitness_epsilon);
  aligner.setInputSource(source);
  aligner.setInputTarget(target);
  Cloud aligned;
  aligner.align(aligned, T_init.matrix().cast<float>());
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.converged = aligner.hasConverged();
  r.fitness_m2 = aligner.getFitnessScore(s.max_correspondence_m);
  Eigen::Isometry3d T;
  T.matrix() = aligner.getFinalTransformation().template cast<double>();
  T.linear() = Eigen::Quaterniond(T.rotation()).normalized().toRotationMatrix();
  r.T_world_sensor = T;
  return r;
}

}  // namespace

ReferenceResult pcl_align(ReferenceMethod method, std::span<const Eigen::Vector3f> source_sensor,
                          std::span<const ModelPoint> target_world, const Eigen::Isometry3d& T_init,
                          const ReferenceSettings& s) {
  if (method == ReferenceMethod::kGicp) {
    pcl::GeneralizedIterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> gicp;
    return run(gicp, source_sensor, target_world, T_init, s);
  }
  pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> icp;
  return run(icp, source_sensor, target_world, T_init, s);
}

}  // namespace vantage::registration
