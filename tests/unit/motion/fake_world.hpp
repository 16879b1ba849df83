#pragma once
// A small fake world for roadmap tests: a 64^3 three-state grid with 8^3 bricks and a "robot"
// that is one sphere whose centre is given by joints 0..2 (joints 3..5 only matter for a fake
// self-collision region). Implements WorkspaceChecker exactly per its contract.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "vantage/motion/roadmap.hpp"
#include "vantage/motion/workspace_checker.hpp"

namespace vantage::motion::test {

enum class Cell : std::uint8_t { kUnknown, kFree, kOccupied };

class FakeWorld final : public WorkspaceChecker {
 public:
  static constexpr int kN = 64;
  static constexpr int kB = 8;
  static constexpr int kNB = kN / kB;
  double radius = 2.0;  // voxels

  std::vector<Cell> cells = std::vector<Cell>(kN * kN * kN, Cell::kUnknown);

  static int index(int x, int y, int z) { return x + kN * (y + kN * z); }
  static BrickId brick(int x, int y, int z) {
    return static_cast<BrickId>(x / kB + kNB * (y / kB + kNB * (z / kB)));
  }
  static Eigen::Vector3d position(const Joints& q) {  // q0..q2 in [-1, 1] -> [6, 58] voxels
    return (q.head<3>().array() * 26.0 + 32.0).matrix();
  }

  CheckResult check_config(const Joints& q, std::vector<BrickId>* touched) const override {
    ++checks;
    const Eigen::Vector3d c = position(q);
    CheckResult r;
    r.status = Status::kFree;
    const int lo[3] = {int(std::floor(c.x() - radius)), int(std::floor(c.y() - radius)), int(std::floor(c.z() - radius))};
    const int hi[3] = {int(std::floor(c.x() + radius)), int(std::floor(c.y() + radius)), int(std::floor(c.z() + radius))};
    for (int k = 0; k < 3; ++k)
      if (lo[k] < 0 || hi[k] >= kN) {
        r.status = Status::kUnknown;  // outside: unknown for good
        return r;
      }
    std::vector<BrickId> local;
    for (int z = lo[2]; z <= hi[2]; ++z)
      for (int y = lo[1]; y <= hi[1]; ++y)
        for (int x = lo[0]; x <= hi[0]; ++x) {
          const Eigen::Vector3d d = ((c - Eigen::Vector3d(x + 0.5, y + 0.5, z + 0.5)).cwiseAbs().array() - 0.5).cwiseMax(0.0).matrix();
          if (d.squaredNorm() > radius * radius) continue;
          const Cell s = cells[index(x, y, z)];
          if (s == Cell::kOccupied) {
            r.status = Status::kOccupied;
            return r;
          }
          if (s == Cell::kUnknown && r.status == Status::kFree) {
            r.status = Status::kUnknown;
            r.blocker_point_m = Eigen::Vector3f(x + 0.5f, y + 0.5f, z + 0.5f);
            local.assign(1, brick(x, y, z));
          }
          if (r.status == Status::kFree) local.push_back(brick(x, y, z));
        }
    if (touched && r.status != Status::kOccupied) touched->insert(touched->end(), local.begin(), local.end());
    return r;
  }

  int samples(const Joints& a, const Joints& b) const {
    return std::max(2, int(std::ceil((position(a) - position(b)).norm() / 1.0)) + 1);
  }

  CheckResult check_motion(const Joints& a, const Joints& b, std::vector<BrickId>* touched) const override {
    const int n = samples(a, b) - 1;
    std::vector<BrickId> all;
    for (int i = 0; i <= n; ++i) {
      std::vector<BrickId> one;
      const CheckResult r = check_config(a + (b - a) * (double(i) / n), &one);
      if (r.status != Status::kFree) {
        if (touched && r.status == Status::kUnknown) touched->insert(touched->end(), one.begin(), one.end());
        return r;
      }
      all.insert(all.end(), one.begin(), one.end());
    }
    if (touched) touched->insert(touched->end(), all.begin(), all.end());
    return CheckResult{Status::kFree, {}};
  }

  bool self_collision(const Joints& q) const override { return q[3] > 0.8; }
  bool motion_self_collision(const Joints& a, const Joints& b) const override {
    const int n = samples(a, b) - 1;
    for (int i = 0; i <= n; ++i)
      if (self_collision(a + (b - a) * (double(i) / n))) return true;
    return false;
  }
  std::size_t brick_count() const override { return kNB * kNB * kNB; }

  /// Sets cells and returns the brick change (computed from the old states, as MapChecker does;
  /// the touch tests stay the base class's conservative ones).
  BrickChange set(const std::vector<std::pair<int, Cell>>& changes) {
    BrickChange out;
    for (const auto& [i, s] : changes) {
      const Cell old = cells[i];
      if (old == s) continue;
      const int x = i % kN, y = (i / kN) % kN, z = i / (kN * kN);
      const BrickId b = brick(x, y, z);
      out.changed.push_back(b);
      if (old == Cell::kFree) {
        out.lost_free.push_back(b);
        out.lost_voxels.emplace_back(b, Eigen::Vector3f(x + 0.5f, y + 0.5f, z + 0.5f));
      }
      cells[i] = s;
    }
    std::stable_sort(out.lost_voxels.begin(), out.lost_voxels.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
    auto uniq = [](std::vector<BrickId>& v) {
      std::sort(v.begin(), v.end());
      v.erase(std::unique(v.begin(), v.end()), v.end());
    };
    uniq(out.changed);
    uniq(out.lost_free);
    return out;
  }

  mutable std::size_t checks = 0;
};

}  // namespace vantage::motion::test
