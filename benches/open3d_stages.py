#!/usr/bin/env python3
"""Open3D timings of the stages wellbim's `examples/stage_times` measures, with the same parameters.

    python open3d_stages.py --ply SCAN.ply --radius R --nb-points 3 --voxel LEAF --dist D \
        --iters 250 --planes 8 --reps 3 [--ror-reps 1]

Prints one JSON line: per stage the median and minimum wall time and the CPU time (user + system of
the process, `time.process_time`) of the median run, in milliseconds.

Stages
  read            open3d.io.read_point_cloud
  radius_outlier  legacy PointCloud.remove_radius_outlier(nb_points, radius). Open3D counts the
                  query point itself and keeps a point when that count is greater than nb_points,
                  i.e. when it has at least nb_points *other* points within the radius: wellbim's rule
                  (docs/algorithms/filter-segment.md) with min_neighbors = nb_points. The kept counts
                  of both are printed so the equivalence is checked on every run.
  voxel_downsample PointCloud.voxel_down_sample(voxel) on the cleaned cloud.
  plane_loop      the usual Open3D recipe for floor + walls: segment_plane(dist, 3, iters) on the
                  downsampled cloud, remove the inliers, repeat for --planes planes (or until fewer
                  than max(500, 5 %) points are left). Seeded (o3d.utility.random.seed).
"""
import argparse
import json
import statistics
import time

import numpy as np
import open3d as o3d


def timed(fn, reps):
    runs, out = [], None
    for _ in range(reps):
        c0, t0 = time.process_time(), time.perf_counter()
        out = fn()
        runs.append(((time.perf_counter() - t0) * 1e3, (time.process_time() - c0) * 1e3))
    runs.sort()
    med = runs[len(runs) // 2]
    return {"median_ms": round(med[0], 2), "min_ms": round(runs[0][0], 2),
            "cpu_ms": round(med[1], 2), "reps": reps}, out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--ply", required=True)
    ap.add_argument("--radius", type=float, required=True)
    ap.add_argument("--nb-points", type=int, default=3)
    ap.add_argument("--voxel", type=float, required=True)
    ap.add_argument("--dist", type=float, required=True)
    ap.add_argument("--iters", type=int, default=250)
    ap.add_argument("--planes", type=int, default=8)
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--ror-reps", type=int, default=0, help="repetitions of the (slow) radius filter; 0 = --reps")
    a = ap.parse_args()
    steps = {}

    steps["read"], pcd = timed(lambda: o3d.io.read_point_cloud(a.ply), a.reps)
    n = len(pcd.points)
    steps["read"].update(points_in=n, points_out=n)

    steps["radius_outlier"], (clean, ind) = timed(
        lambda: pcd.remove_radius_outlier(nb_points=a.nb_points, radius=a.radius), a.ror_reps or a.reps)
    steps["radius_outlier"].update(points_in=n, points_out=len(ind))

    steps["voxel_downsample"], down = timed(lambda: clean.voxel_down_sample(a.voxel), a.reps)
    steps["voxel_downsample"].update(points_in=len(clean.points), points_out=len(down.points))

    def plane_loop():
        o3d.utility.random.seed(7)
        rest, planes = down, []
        while len(rest.points) > max(500, 0.05 * len(down.points)) and len(planes) < a.planes:
            model, inl = rest.segment_plane(a.dist, 3, a.iters)
            planes.append((np.asarray(model).round(4).tolist(), len(inl)))
            rest = rest.select_by_index(inl, invert=True)
        return planes
    steps["plane_loop"], planes = timed(plane_loop, a.reps)
    steps["plane_loop"].update(points_in=len(down.points), points_out=sum(c for _, c in planes),
                               planes=[c for _, c in planes],
                               horizontal=sum(1 for m, _ in planes if abs(m[2]) > 0.9))

    print(json.dumps({"tool": "open3d", "open3d": o3d.__version__, "input": a.ply, "n_points": n,
                      "params": vars(a), "steps": steps}))


if __name__ == "__main__":
    main()
