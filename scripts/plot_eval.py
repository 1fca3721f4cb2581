"""Plots of an apace-eval output folder (paper Fig. 4 shape).

Usage: /usr/bin/python3 scripts/plot_eval.py DIR
Reads DIR/results.json, DIR/scene.json and DIR/runs/<planner>_v<vmax>_run<k>.csv; writes per top speed
  DIR/paths_v<vmax>.png           top and side views: true path and VO estimate of run 0 per planner
  DIR/features_error_v<vmax>.png  matched features and position error over time (run 0 per planner)
Needs Debian's python3-matplotlib, so run Debian's interpreter.
"""
import csv
import json
import math
import os
import sys

try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Polygon, Rectangle
except ImportError as exc:  # pragma: no cover - depends on the machine
    sys.exit(f"plot_eval.py: matplotlib missing ({exc}); run scripts/install-deps and use /usr/bin/python3")

TEXTURE_COLORS = {"rich": "#d9534f", "grid": "#7f7f7f", "none": "#c8c8c8"}
PLANNER_COLORS = {"pag": "#1f77b4", "paw": "#ff7f0e", "apace": "#2ca02c"}


def box_corners_xy(center, size, yaw):
    c, s = math.cos(yaw), math.sin(yaw)
    hx, hy = size[0] / 2, size[1] / 2
    return [(center[0] + c * dx - s * dy, center[1] + s * dx + c * dy)
            for dx, dy in ((-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy))]


def read_run(path):
    with open(path) as f:
        return [{k: float(v) for k, v in r.items()} for r in csv.DictReader(f)]


def speed_tag(v):
    return f"{v:g}"


def main(out_dir):
    with open(os.path.join(out_dir, "results.json")) as f:
        doc = json.load(f)
    results = doc["results"]
    # Several texture seeds: run files are tagged _t<seed>; the plots show the first seed.
    seeds = doc.get("texture_seeds", [])
    seed_tag = f"_t{seeds[0]}" if len(seeds) > 1 else ""
    if seed_tag:
        results = [r for r in results if r.get("texture_seed") == seeds[0]]
    with open(os.path.join(out_dir, "scene.json")) as f:
        scene = json.load(f)
    speeds = sorted({r["vmax_mps"] for r in results})
    for v in speeds:
        rows = [r for r in results if r["vmax_mps"] == v]
        runs = {}
        for r in rows:
            p = os.path.join(out_dir, "runs", f"{r['planner']}_v{speed_tag(v)}{seed_tag}_run0.csv")
            if os.path.exists(p):
                runs[r["planner"]] = read_run(p)
        if not runs:
            continue
        # Paths: top and side views.
        fig, (top, side) = plt.subplots(2, 1, figsize=(11, 8), gridspec_kw={"height_ratios": [2, 1]})
        wmin, wmax = scene["world_min_m"], scene["world_max_m"]
        for ax, (i, j), label in ((top, (0, 1), "y [m]"), (side, (0, 2), "z [m]")):
            ax.add_patch(Rectangle((wmin[i], wmin[j]), wmax[i] - wmin[i], wmax[j] - wmin[j], fill=False, lw=1.5))
            ax.set_xlabel("x [m]")
            ax.set_ylabel(label)
            ax.set_aspect("equal")
            ax.set_xlim(wmin[i] - 0.5, wmax[i] + 0.5)
            ax.set_ylim(wmin[j] - 0.5, wmax[j] + 0.5)
        for ob in scene["obstacles"]:
            color = TEXTURE_COLORS.get(ob["texture"], "#c8c8c8")
            corners = box_corners_xy(ob["center_m"], ob["size_m"], ob["yaw_rad"])
            top.add_patch(Polygon(corners, closed=True, fc=color, ec="k", alpha=0.5))
            xs = [p[0] for p in corners]
            zc, sz = ob["center_m"][2], ob["size_m"][2]
            side.add_patch(Rectangle((min(xs), zc - sz / 2), max(xs) - min(xs), sz, fc=color, ec="k", alpha=0.3))
        for name, data in runs.items():
            c = PLANNER_COLORS.get(name, "k")
            for ax, (a, b) in ((top, ("x", "y")), (side, ("x", "z"))):
                ax.plot([d[f"{a}_true_m"] for d in data], [d[f"{b}_true_m"] for d in data], "-", color=c, lw=2,
                        label=f"{name} ground truth" if ax is top else None)
                ax.plot([d[f"{a}_est_m"] for d in data], [d[f"{b}_est_m"] for d in data], "--", color=c, lw=1.5,
                        label=f"{name} VO estimate" if ax is top else None)
            # Yaw arrows every second on the true path.
            for d in data[::20]:
                top.arrow(d["x_true_m"], d["y_true_m"], 0.5 * math.cos(d["yaw_true_rad"]),
                          0.5 * math.sin(d["yaw_true_rad"]), head_width=0.12, color=c, length_includes_head=True)
        for ax, (i, j) in ((top, (0, 1)), (side, (0, 2))):
            ax.plot(scene["start_m"][i], scene["start_m"][j], "go", ms=8)
            ax.plot(scene["goal_m"][i], scene["goal_m"][j], "r*", ms=12)
        top.legend(loc="upper left", fontsize=8, ncol=3)
        top.set_title(f"{scene.get('name', '')}: run 0 per planner at {speed_tag(v)} m/s (solid: truth, dashed: VO)")
        fig.tight_layout()
        fig.savefig(os.path.join(out_dir, f"paths_v{speed_tag(v)}.png"), dpi=110)
        plt.close(fig)

        # Matched features and error over time (paper Fig. 4 shape).
        fig, axes = plt.subplots(len(runs), 1, figsize=(9, 2.6 * len(runs)), sharex=True, squeeze=False)
        for ax, (name, data) in zip(axes[:, 0], runs.items()):
            t = [d["t_s"] for d in data]
            ax.plot(t, [d["matched"] for d in data], color="#17becf", lw=2, label="matched features")
            ax.set_ylabel("matched")
            ax2 = ax.twinx()
            ax2.plot(t, [d["error_m"] for d in data], color="#e377c2", lw=2, label="position error")
            ax2.set_ylabel("error [m]")
            lost = [d["t_s"] for d in data if d["lost"] > 0.5]
            if lost:
                ax.plot(lost, [0] * len(lost), "k|", ms=8, label="lost")
            ax.set_title(name)
            ax.legend(loc="upper left", fontsize=8)
            ax2.legend(loc="upper right", fontsize=8)
        axes[-1, 0].set_xlabel("t [s]")
        fig.tight_layout()
        fig.savefig(os.path.join(out_dir, f"features_error_v{speed_tag(v)}.png"), dpi=110)
        plt.close(fig)


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: plot_eval.py DIR")
    main(sys.argv[1])
