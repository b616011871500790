#include "tmls/nav/chain_adjustment.hpp"

#include <algorithm>
#include <cmath>

namespace tmls::nav {

ChainAdjustment::ChainAdjustment(const std::vector<FilterModel>& models, const std::vector<Node>& nodes,
                                 const std::vector<Site>& sites, const NoiseDensities& q, const SolverOptions& options)
    : models_(models), nodes_(nodes), sites_(sites), q_(q), options_(options) {
  refold();
  active_.assign(sites.size(), 0);
  for (std::size_t i = 0; i < sites.size(); ++i) active_[i] = sites[i].filled ? 1 : 0;
  lin_.heading.assign(sites.size(), 0.0);
  lin_.pitch.assign(sites.size(), 0.0);
}

void ChainAdjustment::refold() {
  left_out_.clear();
  chains_.clear();
  for (const FilterModel& m : models_) chains_.push_back(build_chain(m, nodes_, sites_, q_));
}

std::set<std::string> ChainAdjustment::control_labels() const {
  std::set<std::string> labels;
  for (std::size_t i = 0; i < sites_.size(); ++i)
    if (active_[i] && sites_[i].is_position()) labels.insert(sites_[i].label());
  return labels;
}

void ChainAdjustment::set_anchor() {
  left_out_.clear();
  for (std::size_t i = 0; i < sites_.size(); ++i)
    if (active_[i] && sites_[i].is_position()) {
      const Site& s = sites_[i];
      const Vec3 r_obs = s.target_nav - R_nav_from_attitude(s.attitude_dr) * s.lever_body;
      anchor_ = r_obs - s.position_dr;
      return;
    }
}

std::vector<SmoothedSites> ChainAdjustment::run(const std::vector<char>& active, bool window_nis) const {
  std::vector<SmoothedSites> out;
  for (std::size_t mi = 0; mi < models_.size(); ++mi) {
    const CompositeChain& c = chains_[mi];
    out.push_back(smooth_sites(models_[mi], c.node, c.transition(), sites_, active, lin_, anchor_, &c, window_nis));
  }
  return out;
}

int ChainAdjustment::iterate() {
  left_out_.clear();
  std::fill(lin_.heading.begin(), lin_.heading.end(), 0.0);
  std::fill(lin_.pitch.begin(), lin_.pitch.end(), 0.0);
  int it = 0;
  for (; it < options_.max_iterations; ++it) {
    current_ = run(active_, true);
    double change = 0.0;
    for (std::size_t i = 0; i < sites_.size(); ++i) {
      // Only a position site is linearised (the pitch rows are linear; the windows
      // folded into the chain have no step of their own).
      if (!sites_[i].is_position()) continue;
      double h = 0.0, p = 0.0;
      for (std::size_t mi = 0; mi < models_.size(); ++mi) {
        const VecX& x = current_[mi].x[chains_[mi].step_of_node(sites_[i].node)];
        if (models_[mi].has_state(ErrorState::heading)) h = x(models_[mi].col(ErrorState::heading));
        if (models_[mi].has_state(ErrorState::pitch)) p = x(models_[mi].col(ErrorState::pitch));
        if (models_[mi].has_state(ErrorState::heading_wander)) h += x(models_[mi].col(ErrorState::heading_wander));
        if (models_[mi].has_state(ErrorState::pitch_wander)) p += x(models_[mi].col(ErrorState::pitch_wander));
      }
      const double lever = sites_[i].lever_body.norm();
      change = std::max(change, lever * std::max(std::abs(h - lin_.heading[i]), std::abs(p - lin_.pitch[i])));
      lin_.heading[i] = h;
      lin_.pitch[i] = p;
    }
    if (change < options_.secondary_threshold_m) break;
  }
  return it + 1;
}

LeaveOneOut ChainAdjustment::leave_one_out(const std::string& label) const {
  if (const auto kept = left_out_.find(label); kept != left_out_.end()) return kept->second;
  std::vector<char> act = active_;
  for (std::size_t i = 0; i < sites_.size(); ++i)
    if (sites_[i].is_position() && sites_[i].label() == label) act[i] = 0;
  const std::vector<SmoothedSites> loo = run(act, false);
  LeaveOneOut out;
  for (std::size_t i = 0; i < sites_.size(); ++i) {
    if (!active_[i] || !sites_[i].is_position() || sites_[i].label() != label) continue;
    out.site = i;
    for (std::size_t mi = 0; mi < models_.size(); ++mi) {
      const std::size_t t = chains_[mi].step_of_node(sites_[i].node);
      int d = 0;
      Vec3 r = Vec3::Zero();
      out.chi_square += residual_statistic(models_[mi], sites_[i], anchor_, lin_.heading[i], lin_.pitch[i],
                                           loo[mi].x[t], loo[mi].P[t], &d, &r, &out.information_nav);
      out.dof += d;
      out.residual_nav += r;
      if (!current_.empty() && !std::isnan(current_[mi].site_nis[i])) {
        out.forward_nis += current_[mi].site_nis[i];
        out.forward_dof += current_[mi].site_dof[i];
      }
    }
  }
  left_out_.emplace(label, out);
  return out;
}

void ChainAdjustment::deactivate(const std::string& label) {
  left_out_.clear();
  for (std::size_t i = 0; i < sites_.size(); ++i)
    if (sites_[i].is_position() && sites_[i].label() == label) active_[i] = 0;
}

}  // namespace tmls::nav
