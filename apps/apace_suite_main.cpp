// apace-suite: the planners on many generated worlds, judged on the exact geometry.
//   apace-suite --out DIR [--families all|F,..] [--worlds N] [--seed S] [--planners pag,apace]
//               [--modes budgets,deadline] [--config FILE] [--jobs N] [--no-plot] [--require-valid]
// Writes DIR/suite.json (groups per mode, planner and family; the failures; every row),
// DIR/table.md, DIR/rows.csv, DIR/suite.png and each world's file in DIR/worlds/ (so a
// failure can be replanned with apace-plan --scenario DIR/worlds/FILE). Prints table.md.
// Exit 0 ran (1 with --require-valid when a plan is not valid), 2 bad usage or input.
#include <filesystem>
#include <iostream>

#include "apace/app/cli.hpp"
#include "apace/app/plan_report.hpp"
#include "apace/app/world_suite.hpp"
#include "apace/planner/planner_config.hpp"

namespace {

constexpr const char* kUsage =
    "usage: apace-suite --out DIR [--families all|F,..] [--worlds N] [--seed S] [--planners pag,apace]\n"
    "                   [--modes budgets,deadline] [--config FILE] [--jobs N] [--no-plot] [--require-valid]\n"
    "  --families LIST   world families (apace-worlds --help), default all\n"
    "  --worlds N        worlds per family (default 3); world i has seed S + i\n"
    "  --seed S          first seed (default 1)\n"
    "  --planners LIST   pag, apace, paw (default pag,apace)\n"
    "  --modes LIST      budgets (iteration budgets only, reproducible) and/or deadline (default both)\n"
    "  --config FILE     planner parameters YAML (config/planner.yaml); one set for every world\n"
    "  --jobs N          worlds planned at once (default 1; timings are under load above 1)\n"
    "  --no-plot         skip suite.png\n"
    "  --require-valid   exit 1 when any plan is not valid on the exact geometry\n";

int fail(const std::string& what) {
  std::cerr << "apace-suite: " << what << "\n";
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace apace;
  const CliSpec spec{"apace-suite",
                     kUsage,
                     {"--out", "--families", "--worlds", "--seed", "--planners", "--modes", "--config", "--jobs"},
                     {"--no-plot", "--require-valid"}};
  int code = 0;
  const auto args = parse_cli(argc, argv, spec, &code);
  if (!args) return code;
  if (!args->positional.empty()) return fail("unexpected argument '" + args->positional.front() + "' (see --help)");
  const auto out = args->get("--out");
  if (!out) return fail("--out DIR is required (see --help)");
  SuiteOptions o;
  long long seed = 1;
  if (auto v = args->get("--worlds"); v && !parse_count(*v, 1, 100000, &o.worlds_per_family)) {
    return fail("--worlds must be 1..100000");
  }
  if (auto v = args->get("--seed"); v && !parse_count(*v, 0LL, (1LL << 62), &seed)) return fail("--seed must be 0..2^62");
  if (auto v = args->get("--jobs"); v && !parse_count(*v, 1, 64, &o.jobs)) return fail("--jobs must be 1..64");
  o.seed = static_cast<std::uint64_t>(seed);
  for (const std::string& name : split_list(args->get("--families").value_or("all"))) {
    if (name == "all") {
      o.families.insert(o.families.end(), all_families().begin(), all_families().end());
      continue;
    }
    auto f = parse_family(name);
    if (!f) return fail("--families: " + f.error().message);
    o.families.push_back(*f);
  }
  o.planners = split_list(args->get("--planners").value_or("pag,apace"));
  o.modes = split_list(args->get("--modes").value_or("budgets,deadline"));
  if (o.families.empty() || o.planners.empty() || o.modes.empty()) return fail("--families, --planners and --modes need items");
  if (auto c = args->get("--config")) {
    auto config = load_planner_config(*c);
    if (!config) return fail(config.error().message);
    o.config = *config;
  }
  o.worlds_dir = *out + "/worlds";
  std::error_code ec;
  std::filesystem::create_directories(o.worlds_dir, ec);
  if (ec) return fail("cannot create " + o.worlds_dir + ": " + ec.message());

  auto rows = run_world_suite(o, [](const std::string& line) { std::cerr << line << "\n"; });
  if (!rows) return fail(rows.error().message);
  const auto groups = summarize_suite(*rows, o);
  const MachineInfo machine = machine_info();
  const std::string table = suite_table_md(*rows, groups, o, machine);
  for (const auto& [name, text] : {std::pair{"suite.json", suite_json(*rows, groups, o, machine)},
                                   std::pair{"table.md", table}, std::pair{"rows.csv", suite_rows_csv(*rows)}}) {
    if (auto s = write_text_file(*out + "/" + name, text); !s) return fail(s.error().message);
  }
  if (!args->has("--no-plot")) {
    if (auto s = run_plot_script("plot_suite.py", {*out + "/rows.csv", *out + "/suite.png"}); !s) {
      std::cerr << "apace-suite: no plot: " << s.error().message << "\n";
    }
  }
  std::cout << table;
  bool all_valid = true;
  for (const SuiteRow& r : *rows) all_valid = all_valid && r.valid;
  return args->has("--require-valid") && !all_valid ? 1 : 0;
}
