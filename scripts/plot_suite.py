#!/usr/bin/env python3
"""apace-suite's plot: DIR/rows.csv -> suite.png.

Left: valid-plan share per family and planner (iteration budgets only, else the first mode).
Middle: plan-time distribution per planner under the deadline (log scale, deadline marked).
Right: exact clearance of every returned plan against the validation clearance.

Usage: /usr/bin/python3 scripts/plot_suite.py ROWS.csv OUT.png
Run with Debian's interpreter (it sees python3-matplotlib); apace-suite does so itself.
"""
import csv
import sys

try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    sys.exit("plot_suite.py: matplotlib missing: run scripts/install-deps and use /usr/bin/python3")


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    with open(sys.argv[1], newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit("plot_suite.py: no rows in " + sys.argv[1])
    modes = list(dict.fromkeys(r["mode"] for r in rows))
    planners = list(dict.fromkeys(r["planner"] for r in rows))
    families = list(dict.fromkeys(r["family"] for r in rows))
    quality_mode = "budgets" if "budgets" in modes else modes[0]
    timing_mode = "deadline" if "deadline" in modes else modes[0]
    fig, axes = plt.subplots(1, 3, figsize=(17, 5.5))

    width = 0.8 / len(planners)
    for k, p in enumerate(planners):
        shares = []
        for fam in families:
            sel = [r for r in rows if r["mode"] == quality_mode and r["planner"] == p and r["family"] == fam]
            shares.append(100.0 * sum(r["outcome"] == "valid" for r in sel) / max(1, len(sel)))
        axes[0].bar([i + k * width for i in range(len(families))], shares, width, label=p)
    axes[0].set_xticks([i + 0.4 - width / 2 for i in range(len(families))])
    axes[0].set_xticklabels(families, rotation=30, ha="right")
    axes[0].set_ylabel("valid plans [%] (" + quality_mode + ")")
    axes[0].set_ylim(0, 105)
    axes[0].legend()

    data = [[float(r["plan_ms"]) for r in rows if r["mode"] == timing_mode and r["planner"] == p] for p in planners]
    axes[1].boxplot(data, labels=planners, whis=(1, 99))
    axes[1].set_yscale("log")
    axes[1].axhline(250.0, color="r", linestyle="--", label="0.25 s deadline")
    axes[1].set_ylabel("plan time [ms] (" + timing_mode + ")")
    axes[1].legend()

    for p in planners:
        sel = [r for r in rows if r["mode"] == quality_mode and r["planner"] == p and r["length_m"] not in ("0", "")]
        axes[2].scatter([float(r["min_clearance_m"]) for r in sel], [float(r["min_clearance_exact_m"]) for r in sel],
                        s=10, label=p)
    axes[2].axhline(0.3, color="r", linestyle="--", label="validation clearance")
    axes[2].plot([0, 1.5], [0, 1.5], color="grey", linewidth=0.8)
    axes[2].set_xlabel("min clearance, planner's ESDF [m]")
    axes[2].set_ylabel("min clearance, exact geometry [m]")
    axes[2].legend()
    fig.tight_layout()
    fig.savefig(sys.argv[2], dpi=110)


if __name__ == "__main__":
    main()
