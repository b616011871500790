#include "tmls/scan/target_matching.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <unordered_map>

#include "tmls/core/angles.hpp"
#include "tmls/core/numbers.hpp"

namespace tmls::scan {

Vec3 HorizontalRigid::apply(const Vec3& p) const {
  const double c = std::cos(rotation_rad), s = std::sin(rotation_rad);
  return Vec3(c * p.x() - s * p.y(), s * p.x() + c * p.y(), p.z()) + translation;
}

HorizontalRigid fit_horizontal(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  Vec3 ma = Vec3::Zero(), mb = Vec3::Zero();
  for (std::size_t k = 0; k < a.size(); ++k) {
    ma += a[k];
    mb += b[k];
  }
  ma /= static_cast<double>(a.size());
  mb /= static_cast<double>(b.size());
  double sxx = 0, sxy = 0;  // sum of dot and cross of centred horizontal vectors
  for (std::size_t k = 0; k < a.size(); ++k) {
    const Vec3 da = a[k] - ma, db = b[k] - mb;
    sxx += da.x() * db.x() + da.y() * db.y();
    sxy += da.x() * db.y() - da.y() * db.x();
  }
  HorizontalRigid t;
  t.rotation_rad = std::atan2(sxy, sxx);
  t.translation = Vec3::Zero();
  t.translation = mb - t.apply(ma);
  return t;
}

namespace {

// Targets hashed on a horizontal grid for nearest-target queries.
class TargetGrid {
 public:
  TargetGrid(const std::vector<Target>& targets, double cell_m) : targets_(targets), cell_(cell_m) {
    for (std::size_t j = 0; j < targets.size(); ++j) {
      cells_[key(cell_of(targets[j].position_nav.x()), cell_of(targets[j].position_nav.y()))].push_back(
          static_cast<int>(j));
    }
  }

  // Nearest target within `gate` (3D distance) and unambiguous; -1 if none.
  int nearest(const Vec3& p, double gate, double* distance) const {
    const std::int64_t cx = cell_of(p.x()), cy = cell_of(p.y());
    double best = std::numeric_limits<double>::infinity(), second = best;
    int best_j = -1;
    for (std::int64_t dx = -1; dx <= 1; ++dx) {
      for (std::int64_t dy = -1; dy <= 1; ++dy) {
        auto it = cells_.find(key(cx + dx, cy + dy));
        if (it == cells_.end()) continue;
        for (int j : it->second) {
          const double d = (targets_[static_cast<std::size_t>(j)].position_nav - p).norm();
          if (d < best) {
            second = best;
            best = d;
            best_j = j;
          } else if (d < second) {
            second = d;
          }
        }
      }
    }
    if (best_j < 0 || best > gate || second < best + 0.5 * gate) return -1;
    if (distance) *distance = best;
    return best_j;
  }

 private:
  std::int64_t cell_of(double v) const { return static_cast<std::int64_t>(std::floor(v / cell_)); }
  static std::int64_t key(std::int64_t x, std::int64_t y) { return x * 73856093LL ^ y * 19349663LL; }

  const std::vector<Target>& targets_;
  double cell_;
  std::unordered_map<std::int64_t, std::vector<int>> cells_;
};

struct Solution {
  std::vector<int> target_of;
  std::vector<double> distance;
  int matched = 0;
  double mean_distance = 0.0;
  HorizontalRigid seed;
};

}  // namespace

MatchResult match_targets(const std::vector<Vec3>& centres, const std::vector<double>& times,
                          const std::vector<Target>& targets, const MatchOptions& opt) {
  const int n = static_cast<int>(centres.size());
  MatchResult result;
  result.target_of.assign(centres.size(), -1);
  result.distance_m.assign(centres.size(), kNaN);
  if (n == 0 || targets.empty()) return result;
  const TargetGrid grid(targets, std::max(opt.gate_m, 0.05));

  // 1. Hypotheses: (transform, seed centre, inliers near the seed).
  struct Hypothesis {
    HorizontalRigid transform;
    int seed = 0;
    int inliers = 0;
    double distance_sum = 0.0;
  };
  auto score = [&](Hypothesis& h, int lo, int hi) {
    h.inliers = 0;
    h.distance_sum = 0.0;
    for (int i = std::max(0, lo); i <= std::min(n - 1, hi); ++i) {
      double d = 0.0;
      if (grid.nearest(h.transform.apply(centres[static_cast<std::size_t>(i)]), opt.gate_m, &d) >= 0) {
        ++h.inliers;
        h.distance_sum += d;
      }
    }
  };
  std::vector<Hypothesis> hypotheses;
  {
    Hypothesis identity;
    identity.seed = 0;
    score(identity, 0, n - 1);
    hypotheses.push_back(identity);
  }
  // Target pairs by horizontal distance (both orders).
  struct Pair {
    double distance;
    int a, b;
  };
  std::vector<Pair> pairs;
  for (int a = 0; a < static_cast<int>(targets.size()); ++a) {
    for (int b = 0; b < static_cast<int>(targets.size()); ++b) {
      if (a == b) continue;
      const double d = horizontal_distance(targets[static_cast<std::size_t>(a)].position_nav,
                                           targets[static_cast<std::size_t>(b)].position_nav);
      if (d >= opt.min_pair_distance_m) pairs.push_back({d, a, b});
    }
  }
  std::sort(pairs.begin(), pairs.end(), [](const Pair& x, const Pair& y) { return x.distance < y.distance; });
  for (int i = 0; i < n; ++i) {
    for (int k = i + 1; k <= std::min(n - 1, i + opt.pair_window); ++k) {
      const Vec3& ci = centres[static_cast<std::size_t>(i)];
      const Vec3& ck = centres[static_cast<std::size_t>(k)];
      const double d = horizontal_distance(ci, ck);
      if (d < opt.min_pair_distance_m) continue;
      const double tol = opt.pair_tolerance_m + opt.pair_tolerance_rel * d;
      auto it = std::lower_bound(pairs.begin(), pairs.end(), d - tol,
                                 [](const Pair& p, double v) { return p.distance < v; });
      for (; it != pairs.end() && it->distance <= d + tol; ++it) {
        const Vec3& ta = targets[static_cast<std::size_t>(it->a)].position_nav;
        const Vec3& tb = targets[static_cast<std::size_t>(it->b)].position_nav;
        if (std::fabs((tb.z() - ta.z()) - (ck.z() - ci.z())) > tol) continue;
        Hypothesis h;
        h.seed = i;
        h.transform = fit_horizontal({ci, ck}, {ta, tb});
        score(h, i - opt.score_window, i + opt.score_window);
        if (h.inliers >= 2) hypotheses.push_back(h);
      }
    }
  }
  std::sort(hypotheses.begin(), hypotheses.end(), [](const Hypothesis& x, const Hypothesis& y) {
    if (x.inliers != y.inliers) return x.inliers > y.inliers;
    return x.distance_sum < y.distance_sum;
  });

  // 2. Grow the best few along the sequence with local transforms.
  auto grow = [&](const Hypothesis& h) {
    Solution s;
    s.seed = h.transform;
    s.target_of.assign(centres.size(), -1);
    s.distance.assign(centres.size(), kNaN);
    auto local = [&](const std::vector<int>& neighbours) -> HorizontalRigid {
      if (neighbours.size() < 2) return h.transform;
      std::vector<Vec3> a, b;
      for (int m : neighbours) {
        a.push_back(centres[static_cast<std::size_t>(m)]);
        b.push_back(targets[static_cast<std::size_t>(s.target_of[static_cast<std::size_t>(m)])].position_nav);
      }
      double spread = 0.0;
      for (const Vec3& p : a) spread = std::max(spread, horizontal_distance(p, a.front()));
      return spread >= opt.min_pair_distance_m ? fit_horizontal(a, b) : h.transform;
    };
    auto try_match = [&](int i, const HorizontalRigid& t) {
      double d = 0.0;
      const int j = grid.nearest(t.apply(centres[static_cast<std::size_t>(i)]), opt.gate_m, &d);
      if (j >= 0) {
        s.target_of[static_cast<std::size_t>(i)] = j;
        s.distance[static_cast<std::size_t>(i)] = d;
      }
    };
    std::vector<int> recent;
    for (int i = h.seed; i < n; ++i) {
      try_match(i, local(recent));
      if (s.target_of[static_cast<std::size_t>(i)] >= 0) {
        recent.push_back(i);
        if (static_cast<int>(recent.size()) > opt.local_neighbours) recent.erase(recent.begin());
      }
    }
    recent.clear();
    for (int i = h.seed; i < std::min(n, h.seed + 64); ++i) {  // neighbours after the seed
      if (s.target_of[static_cast<std::size_t>(i)] >= 0 && static_cast<int>(recent.size()) < opt.local_neighbours) {
        recent.push_back(i);
      }
    }
    for (int i = h.seed - 1; i >= 0; --i) {
      try_match(i, local(recent));
      if (s.target_of[static_cast<std::size_t>(i)] >= 0) {
        recent.insert(recent.begin(), i);
        if (static_cast<int>(recent.size()) > opt.local_neighbours) recent.pop_back();
      }
    }
    // One target, two centres in one crossing: the nearer keeps it.
    for (int i = 0; i < n; ++i) {
      const int j = s.target_of[static_cast<std::size_t>(i)];
      if (j < 0) continue;
      for (int k = i + 1; k < n && times[static_cast<std::size_t>(k)] - times[static_cast<std::size_t>(i)] <
                                       opt.same_crossing_s;
           ++k) {
        if (s.target_of[static_cast<std::size_t>(k)] != j) continue;
        const int loser = s.distance[static_cast<std::size_t>(k)] < s.distance[static_cast<std::size_t>(i)] ? i : k;
        s.target_of[static_cast<std::size_t>(loser)] = -1;
        s.distance[static_cast<std::size_t>(loser)] = kNaN;
        if (loser == i) break;
      }
    }
    double sum = 0.0;
    for (int i = 0; i < n; ++i) {
      if (s.target_of[static_cast<std::size_t>(i)] >= 0) {
        ++s.matched;
        sum += s.distance[static_cast<std::size_t>(i)];
      }
    }
    s.mean_distance = s.matched > 0 ? sum / s.matched : 0.0;
    return s;
  };

  Solution best;
  bool have = false;
  const int grown = std::min<int>(static_cast<int>(hypotheses.size()), std::max(1, opt.hypotheses_grown));
  for (int g = 0; g < grown; ++g) {
    Solution s = grow(hypotheses[static_cast<std::size_t>(g)]);
    auto better = [&](const Solution& x, const Solution& y) {
      if (x.matched != y.matched) return x.matched > y.matched;
      if (std::fabs(x.mean_distance - y.mean_distance) > 1e-3) return x.mean_distance < y.mean_distance;
      return std::fabs(wrap_pi(x.seed.rotation_rad)) < std::fabs(wrap_pi(y.seed.rotation_rad));
    };
    if (!have || better(s, best)) {
      best = std::move(s);
      have = true;
    }
  }
  // The identity is always a candidate (it may not be in the top by local inliers).
  if (hypotheses.front().seed != 0 || hypotheses.front().transform.rotation_rad != 0.0) {
    Hypothesis identity;
    Solution s = grow(identity);
    if (s.matched > best.matched) best = std::move(s);
  }
  result.target_of = std::move(best.target_of);
  result.distance_m = std::move(best.distance);
  result.seed = best.seed;
  result.matched = best.matched;
  return result;
}

}  // namespace tmls::scan
