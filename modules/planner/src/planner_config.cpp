#include "apace/planner/planner_config.hpp"

#include <limits>

#include "apace/core/yaml_reader.hpp"

namespace apace {

namespace {


void read_budget(const YamlNode& node, MinimizerBudget& b) {
  b.max_evaluations = static_cast<int>(node.number_or("max_evaluations", b.max_evaluations, 1, 1e6));
  b.max_time_s = node.number_or("max_time_s", b.max_time_s, 0.0, 10.0);
  b.xtol_rel = node.number_or("xtol_rel", b.xtol_rel, 0.0, 1.0);
  b.ftol_rel = node.number_or("ftol_rel", b.ftol_rel, 0.0, 1.0);
  b.lbfgs_memory = static_cast<int>(node.number_or("lbfgs_memory", b.lbfgs_memory, 1, 100));
}

Result<PlannerConfig> read(YamlDoc& doc) {
  PlannerConfig c;
  const YamlNode root = doc.root();
  if (doc.ok() && root.is_map()) {
    const auto version = root.optional("version");
    if (version) version->integer(1, 1);
    c.deadline_s = root.number_or("deadline_s", c.deadline_s, 1e-4, 3600.0);
    if (auto f = root.optional("frontend")) {
      c.frontend.astar.clearance_m = f->number_or("clearance_m", c.frontend.astar.clearance_m, 0.0, 5.0);
      c.frontend.astar.max_expansions =
          static_cast<std::int64_t>(f->number_or("max_expansions", static_cast<double>(c.frontend.astar.max_expansions), 1, 1e9));
      c.frontend.astar.heuristic_weight =
          f->number_or("heuristic_weight", c.frontend.astar.heuristic_weight, 1.0, 10.0);
      c.frontend.initial.knot_distance_m = f->number_or("knot_distance_m", c.frontend.initial.knot_distance_m, 0.05, 5.0);
      c.frontend.initial.cruise_fraction = f->number_or("cruise_fraction", c.frontend.initial.cruise_fraction, 0.1, 1.0);
      c.frontend.initial.max_control_points =
          static_cast<int>(f->number_or("max_control_points", c.frontend.initial.max_control_points, 8, 4096));
      c.frontend.max_time_s = f->number_or("max_time_s", c.frontend.max_time_s, 0.0, 10.0);
      f->finish();
    }
    if (auto p = root.optional("position")) {
      auto& pc = c.position;
      pc.w_smooth = p->number_or("w_smooth", pc.w_smooth, 0.0, 1e6);
      pc.w_collision = p->number_or("w_collision", pc.w_collision, 0.0, 1e9);
      pc.w_feasibility = p->number_or("w_feasibility", pc.w_feasibility, 0.0, 1e9);
      pc.w_time = p->number_or("w_time", pc.w_time, 0.0, 1e9);
      pc.clearance_m = p->number_or("clearance_m", pc.clearance_m, 0.0, 5.0);
      pc.samples_per_segment = static_cast<int>(p->number_or("samples_per_segment", pc.samples_per_segment, 1, 64));
      pc.feasibility_margin = p->number_or("feasibility_margin", pc.feasibility_margin, 0.5, 1.0);
      pc.max_reallocations = static_cast<int>(p->number_or("max_reallocations", pc.max_reallocations, 0, 20));
      pc.max_collision_boosts = static_cast<int>(p->number_or("max_collision_boosts", pc.max_collision_boosts, 0, 20));
      pc.max_clearance_stretches =
          static_cast<int>(p->number_or("max_clearance_stretches", pc.max_clearance_stretches, 0, 20));
      read_budget(*p, pc.budget);
      p->finish();
    }
    if (auto y = root.optional("pag_yaw")) {
      auto& yc = c.pag_yaw;
      yc.lookahead_s = y->number_or("lookahead_s", yc.lookahead_s, 0.0, 20.0);
      yc.optimizer.w_smooth = y->number_or("w_smooth", yc.optimizer.w_smooth, 0.0, 1e6);
      yc.optimizer.w_guide = y->number_or("w_guide", yc.optimizer.w_guide, 0.0, 1e6);
      yc.optimizer.w_rate = y->number_or("w_rate", yc.optimizer.w_rate, 0.0, 1e9);
      yc.optimizer.rate_margin = y->number_or("rate_margin", yc.optimizer.rate_margin, 0.5, 1.0);
      read_budget(*y, yc.optimizer.budget);
      y->finish();
    }
    if (auto a = root.optional("apace")) {
      auto& ac = c.apace;
      ac.w_vc = a->number_or("w_vc", ac.w_vc, 0.0, 1e6);
      ac.w_para = a->number_or("w_para", ac.w_para, 0.0, 1e6);
      ac.a1 = a->number_or("a1", ac.a1, 0.0, 1e6);
      ac.a2 = a->number_or("a2", ac.a2, 0.0, 1e6);
      ac.rho_max_deg = a->number_or("rho_max_deg", ac.rho_max_deg, 0.1, 90.0);
      ac.feature_voxel_m = a->number_or("feature_voxel_m", ac.feature_voxel_m, 0.0, 5.0);
      ac.position_max_evaluations =
          static_cast<int>(a->number_or("position_max_evaluations", ac.position_max_evaluations, 1, 1e6));
      ac.max_features_per_pair = static_cast<int>(a->number_or("max_features_per_pair", ac.max_features_per_pair, 1, 100000));
      ac.yaw_samples = static_cast<int>(a->number_or("yaw_samples", ac.yaw_samples, 12, 72));
      ac.w_guide = a->number_or("w_guide", ac.w_guide, 0.0, 1e6);
      ac.w_covisibility = a->number_or("w_covisibility", ac.w_covisibility, 0.0, 1e6);
      ac.search_max_time_s = a->number_or("search_max_time_s", ac.search_max_time_s, 0.0, 10.0);
      ac.yaw_optimizer.w_smooth = a->number_or("yaw_w_smooth", ac.yaw_optimizer.w_smooth, 0.0, 1e6);
      ac.yaw_optimizer.w_rate = a->number_or("yaw_w_rate", ac.yaw_optimizer.w_rate, 0.0, 1e9);
      if (auto y = a->optional("yaw_budget")) {
        read_budget(*y, ac.yaw_optimizer.budget);
        y->finish();
      }
      a->finish();
    }
    if (auto w = root.optional("paw")) {
      auto& pc = c.paw;
      pc.deadline_s = w->number_or("deadline_s", pc.deadline_s, 1e-3, 3600.0);
      pc.optimizer.w_smooth = w->number_or("w_smooth", pc.optimizer.w_smooth, 0.0, 1e6);
      pc.optimizer.w_rate = w->number_or("w_rate", pc.optimizer.w_rate, 0.0, 1e9);
      pc.optimizer.w_covis = w->number_or("w_covis", pc.optimizer.w_covis, 0.0, 1e6);
      read_budget(*w, pc.optimizer.budget);
      w->finish();
    }
    if (auto v = root.optional("validation")) {
      auto& vc = c.validation;
      vc.min_clearance_m = v->number_or("min_clearance_m", vc.min_clearance_m, 0.0, 5.0);
      vc.sample_dt_s = v->number_or("sample_dt_s", vc.sample_dt_s, 1e-3, 0.5);
      vc.limit_tolerance = v->number_or("limit_tolerance", vc.limit_tolerance, 0.0, 0.5);
      v->finish();
    }
    root.finish();
  } else if (doc.ok() && !root.is_map()) {
    return make_error(ErrorCode::kParseError, "planner config: top level must be a mapping");
  }
  if (!doc.ok()) return Unexpected<Error>{doc.error()};
  return c;
}

}  // namespace

Result<PlannerConfig> load_planner_config(const std::string& path) {
  YamlDoc doc = YamlDoc::from_file(path);
  return read(doc);
}

Result<PlannerConfig> parse_planner_config(const std::string& text, const std::string& source_name) {
  YamlDoc doc = YamlDoc::from_string(text, source_name);
  return read(doc);
}

PlannerConfig iteration_budgets_only(PlannerConfig c) {
  c.deadline_s = 600.0;
  c.frontend.max_time_s = 0.0;
  c.position.budget.max_time_s = 0.0;
  c.pag_yaw.optimizer.budget.max_time_s = 0.0;
  c.apace.search_max_time_s = 0.0;
  c.apace.yaw_optimizer.budget.max_time_s = 0.0;
  c.paw.optimizer.budget.max_time_s = 0.0;
  c.paw.deadline_s = 600.0;
  return c;
}

}  // namespace apace
