"""Camera views of the renderer benchmark from an apace-eval output folder.

Usage: python3 scripts/bench_flight_views.py DIR > bench/data/paper_room_flight_views.csv
Takes run 0 of every row in DIR/runs (<planner>_v<vmax>_run0.csv): every 5th frame, plus the
30 frames of all rows whose camera is closest to a box (the slowest views of the old ray
caster). Writes name,x_m,y_m,z_m,yaw_rad of the body (level: the CSVs carry the yaw only).
"""
import csv
import glob
import json
import math
import os
import sys


def box_distance(p, boxes):
    best = math.inf
    for b in boxes:
        c, s, yaw = b["center_m"], b["size_m"], b["yaw_rad"]
        dx, dy, dz = p[0] - c[0], p[1] - c[1], p[2] - c[2]
        cy, sy = math.cos(yaw), math.sin(yaw)
        q = [abs(cy * dx + sy * dy) - s[0] / 2, abs(-sy * dx + cy * dy) - s[1] / 2, abs(dz) - s[2] / 2]
        best = min(best, math.sqrt(sum(max(x, 0) ** 2 for x in q)) + min(max(q), 0))
    return best


def main(out_dir):
    with open(os.path.join(out_dir, "scene.json")) as f:
        boxes = json.load(f)["obstacles"]
    picked, frames = [], []
    for path in sorted(glob.glob(os.path.join(out_dir, "runs", "*_run0.csv"))):
        tag = os.path.basename(path)[: -len("_run0.csv")]
        with open(path) as f:
            for i, r in enumerate(csv.DictReader(f)):
                yaw = float(r["yaw_true_rad"])
                p = (float(r["x_true_m"]), float(r["y_true_m"]), float(r["z_true_m"]))
                cam = (p[0] + 0.1 * math.cos(yaw), p[1] + 0.1 * math.sin(yaw), p[2])  # 0.1 m ahead (StereoRig)
                e = (f"{tag}_f{i}", p, yaw, box_distance(cam, boxes))
                frames.append(e)
                if i % 5 == 0:
                    picked.append(e)
    names = {e[0] for e in picked}
    for e in sorted(frames, key=lambda e: e[3])[:30]:
        if e[0] not in names:
            picked.append(e)
            names.add(e[0])
    print("name,x_m,y_m,z_m,yaw_rad")
    for n, p, yaw, _ in picked:
        print(f"{n},{p[0]:.4f},{p[1]:.4f},{p[2]:.4f},{yaw:.4f}")


if __name__ == "__main__":
    main(sys.argv[1])
