#!/usr/bin/env python3
"""Histograms of apace-profile's plan times: DIR/plan_times.csv -> DIR/profile.png.

Usage: /usr/bin/python3 scripts/plot_profile.py DIR DEADLINE_S
Run with Debian's interpreter (it sees python3-matplotlib); apace-profile does so itself.
"""
import csv
import os
import sys

try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    sys.exit("plot_profile.py: matplotlib missing: run scripts/install-deps and use /usr/bin/python3")


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    out_dir, deadline_ms = sys.argv[1], 1e3 * float(sys.argv[2])
    plans, stages = {}, {}
    with open(os.path.join(out_dir, "plan_times.csv"), newline="") as f:
        for row in csv.DictReader(f):
            target = plans if row["stage"] == "plan" else stages.setdefault(row["planner"], {})
            key = row["planner"] if row["stage"] == "plan" else row["stage"]
            target.setdefault(key, []).append(float(row["time_ms"]))
    if not plans:
        sys.exit("plot_profile.py: no plan times in plan_times.csv")
    fig, axes = plt.subplots(len(plans), 2, figsize=(11, 3.2 * len(plans)), squeeze=False)
    for row, (planner, times) in enumerate(plans.items()):
        ax = axes[row][0]
        ax.hist(times, bins=80, range=(0.0, 1.05 * max(max(times), deadline_ms)), color="tab:blue")
        if max(times) < 2 * deadline_ms:
            ax.axvline(deadline_ms, color="tab:red", linestyle="--", label=f"deadline {deadline_ms:.0f} ms")
            ax.legend()
        ax.set_title(f"{planner}: plan time ({len(times)} plans)")
        ax.set_xlabel("ms")
        ax.set_ylabel("plans")
        ax = axes[row][1]
        for stage, st in stages.get(planner, {}).items():
            ax.hist(st, bins=60, histtype="step", label=stage)
        ax.set_title(f"{planner}: time per stage")
        ax.set_xlabel("ms")
        ax.legend(fontsize="small")
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, "profile.png"), dpi=90)


if __name__ == "__main__":
    main()
