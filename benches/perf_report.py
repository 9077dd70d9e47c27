#!/usr/bin/env python3
"""Writes docs/performance.md (on stdout) from the JSON files benches/compare_open3d.sh left in WORK."""
import argparse
import datetime
import json
import os
import platform
import statistics


def machine():
    cpu, mem = "?", "?"
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
        for line in open("/proc/meminfo"):
            if line.startswith("MemTotal"):
                mem = f"{int(line.split()[1]) / 1024 / 1024:.1f} GiB"
                break
    except OSError:
        pass
    load = " / ".join(f"{x:.1f}" for x in os.getloadavg())
    return cpu, mem, load


STAGES = [
    ("read", "read", "read", "file → columnar cloud (Open3D: read_point_cloud)"),
    ("radius_outlier", "radius_outlier", "radius_outlier", "same rule, same radius; kept counts must match"),
    ("voxel_downsample", "voxel_downsample", "voxel_downsample", "one centroid per leaf, same leaf"),
    ("RANSAC floor + walls", ("floor_ceiling", "walls"), "plane_loop",
     "wellbim: floor/ceiling + wall planes; Open3D: segment_plane loop, same distance and iterations"),
    ("  (same, wellbim incl. normals)", ("normals", "floor_ceiling", "walls"), "plane_loop",
     "wellbim's planes use normals; Open3D's loop does not"),
]


def ms(step_map, names, key="median_ms"):
    if isinstance(names, str):
        names = (names,)
    vals = [step_map.get(n, {}).get(key) for n in names]
    if any(v is None for v in vals):
        return None
    return sum(vals)


def fmt(v):
    if v is None:
        return "–"
    return f"{v:,.0f}" if v >= 100 else f"{v:.1f}"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--work", required=True)
    ap.add_argument("--sizes", default="")
    ap.add_argument("--whole", default="")
    a = ap.parse_args()
    cpu, mem, load = machine()
    now = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    o3d_version = "?"
    out = []
    p = out.append
    p("# Performance")
    p("")
    p("Produced by `benches/compare_open3d.sh` (do not edit by hand; rerun the script). Every figure is")
    p("the median of several runs; *wall* is elapsed time, *CPU* is user + system time of the process")
    p("(both threads together). Ratios are Open3D ÷ wellbim: above 1 means wellbim is faster.")
    p("")
    p(f"- date: {now}")
    p(f"- machine: {os.cpu_count()} CPUs ({platform.machine()}), {cpu}, {mem} RAM")
    p(f"- load average when the report was written (1 / 5 / 15 min): {load} — the machine is shared;")
    p("  wall times on a busy machine are inflated, CPU times much less so, and both tools ran")
    p("  under the same conditions one after the other.")
    p("- input: `wellbim sample --kind cross --seed 1 --points N` (PLY with labels), the same file for both")
    p("")
    for n in [s for s in a.sizes.split() if s]:
        wpath, opath = f"{a.work}/wellbim-{n}.json", f"{a.work}/open3d-{n}.json"
        if not (os.path.exists(wpath) and os.path.exists(opath)):
            continue
        w, o = json.load(open(wpath)), json.load(open(opath))
        o3d_version = o.get("open3d", o3d_version)
        wp = w["params"]
        p(f"## Stages on {w['n_points']:,} points")
        p("")
        p(f"Parameters (wellbim's defaults for this scan, passed to both): radius {wp['radius']:.4f} m, "
          f"min. {wp['nb_points']} other points (Open3D legacy `nb_points={wp['nb_points']}`), "
          f"leaf {wp['voxel']:.3f} m, plane distance {wp['dist']} m, {wp['ransac_iterations']} RANSAC "
          f"iterations; Open3D {o.get('open3d')}, {o['params']['planes']} planes at most.")
        p("")
        p("| stage | wellbim wall ms | wellbim CPU ms | Open3D wall ms | Open3D CPU ms | ratio (wall) | ratio (CPU) |")
        p("|---|---:|---:|---:|---:|---:|---:|")
        ws, os_ = w["steps"], o["steps"]
        for label, wn, on, _ in STAGES:
            ww, oo = ms(ws, wn), ms(os_, on)
            wc = ms(ws, wn, "cpu_ms") if isinstance(wn, str) else None
            oc = ms(os_, on, "cpu_ms")
            r = f"{oo / ww:.1f}×" if ww and oo else "–"
            rc = f"{oc / wc:.1f}×" if wc and oc else "–"
            p(f"| {label} | {fmt(ww)} | {fmt(wc)} | {fmt(oo)} | {fmt(oc)} | {r} | {rc} |")
        p("")
        ror_w = ws["radius_outlier"]["points_out"]
        ror_o = os_["radius_outlier"]["points_out"]
        same = "identical" if ror_w == ror_o else "DIFFERENT"
        p(f"Kept by the radius filter: wellbim {ror_w:,}, Open3D {ror_o:,} ({same}). "
          f"Voxel output: wellbim {ws['voxel_downsample']['points_out']:,}, "
          f"Open3D {os_['voxel_downsample']['points_out']:,} leaves (the grids are anchored differently). "
          f"Open3D planes: {os_['plane_loop'].get('planes')}. RANSAC sub-stage CPU times are not "
          f"measured separately (–). Whole in-memory chamber pipeline (cables off): "
          f"{fmt(ws['chamber']['median_ms'])} ms wall, {fmt(ws['chamber']['cpu_ms'])} ms CPU.")
        p("")
    rows = {}
    wpath = f"{a.work}/whole.jsonl"
    if os.path.exists(wpath):
        for line in open(wpath):
            r = json.loads(line)
            rows.setdefault(r["label"], []).append(r)
    if rows:
        p("## Whole process")
        p("")
        p("`/usr/bin/time -v wellbim --json -q reconstruct FILE` (read → JSON, sha256 of the file included);")
        p("`sample N` is the generation of the N-point scan itself.")
        p("")
        p("| run | runs | wall s (median) | wall s (min) | CPU s (median) | peak RSS MB (max) |")
        p("|---|---:|---:|---:|---:|---:|")
        for label, rs in rows.items():
            walls = [r["wall_s"] for r in rs]
            p(f"| {label} | {len(rs)} | {statistics.median(walls):.2f} | {min(walls):.2f} | "
              f"{statistics.median(r['cpu_s'] for r in rs):.2f} | {max(r['rss_mb'] for r in rs):,.0f} |")
        p("")
    acc = []
    for n in [s for s in a.whole.split() if s]:
        path = f"{a.work}/accuracy-{n}.json"
        if os.path.exists(path):
            d = json.load(open(path))
            if d.get("accuracy"):
                acc.append((d["n_points"], d["accuracy"]))
    if acc:
        p("## Accuracy at full resolution")
        p("")
        p("The whole pipeline (chamber + cables) on the same files, scored against the sample's truth")
        p("(`eval::cables::cable_metrics`; errors in mm). Accuracy does not drop with more points.")
        p("")
        p("| points | kind | contour IoU | contour Hausdorff cm | height error mm | cables found / true | "
          "centreline median error mm | min coverage | max radius error mm | ghost fraction |")
        p("|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|")
        def num(v, scale=1.0, digits=2):
            return "–" if v is None else f"{v * scale:.{digits}f}"
        for n, x in acc:
            m = x["cables_accuracy"]
            p(f"| {n:,} | {x['kind']} | {num(x.get('contour_iou'), 1.0, 4)} | "
              f"{num(x.get('contour_hausdorff'), 1e2)} | {num(x['chamber_height_error'], 1e3, 1)} | "
              f"{x['cables_found']} / {x['cables_truth']} | {num(m['median_error'], 1e3)} | "
              f"{num(m['min_coverage'])} | {num(m['max_radius_error'], 1e3)} | "
              f"{num(m['ghost_fraction'], 1.0, 3)} |")
        p("")
        p("`tests/full_resolution.rs` asserts it on every `cargo test`: the same wells at 60k, 1M and")
        p("10M points, every issue-3 contour target at each size, and at full resolution cable coverage,")
        p("ghosts and count no worse than at 60k, median centreline and radius errors within 5 mm.")
        p("")
    p("## Targets (issue 7)")
    p("")
    stage = {}
    for n in [s for s in a.sizes.split() if s]:
        wpath, opath = f"{a.work}/wellbim-{n}.json", f"{a.work}/open3d-{n}.json"
        if os.path.exists(wpath) and os.path.exists(opath):
            stage[int(n)] = (json.load(open(wpath))["steps"], json.load(open(opath))["steps"])

    def whole(label):
        rs = rows.get(label)
        if not rs:
            return "not measured"
        w = statistics.median(r["wall_s"] for r in rs)
        c = statistics.median(r["cpu_s"] for r in rs)
        m = max(r["rss_mb"] for r in rs)
        return f"wall {w:.2f} s (min {min(r['wall_s'] for r in rs):.2f}), CPU {c:.2f} s, RSS {m:,.0f} MB"

    def vs(n, wn, on):
        if n not in stage:
            return "not measured"
        ws, os_ = stage[n]
        ww, oo = ms(ws, wn), ms(os_, on)
        wc = ms(ws, wn, "cpu_ms") if isinstance(wn, str) else None
        txt = f"{ww:,.0f} ms wall" + (f" / {wc:,.0f} ms CPU" if wc else "") + f", {oo / ww:.1f}× Open3D (wall)"
        oc = ms(os_, on, "cpu_ms")
        if wc and oc:
            txt += f", {oc / wc:.1f}× (CPU)"
        return txt
    imp = [k for k in rows if k.startswith("import")]
    p("| workload | target | measured here |")
    p("|---|---|---|")
    p(f"| 60k-point well, whole `wellbim reconstruct`, chamber + cables | ≤ 0.15 s | {whole('reconstruct 60000')}; chamber only: {whole('reconstruct --no-cables 60000')} |")
    p(f"| 10M-point scan, whole process | ≤ 15 s, peak RSS ≤ 2.5 GB | {whole('reconstruct 10000000')}; generating it: {whole('sample 10000000')} |")
    p(f"| radius outlier removal, 1M points | ≤ 0.7 s and ≥ 20× faster than Open3D | {vs(1000000, 'radius_outlier', 'radius_outlier')} |")
    p(f"| voxel downsample, 1M points | faster than Open3D | {vs(1000000, 'voxel_downsample', 'voxel_downsample')} |")
    p(f"| RANSAC floor + walls, 1M points | ≥ 3× faster than Open3D's segment_plane loop | {vs(1000000, ('floor_ceiling', 'walls'), 'plane_loop')}; with normals {vs(1000000, ('normals', 'floor_ceiling', 'walls'), 'plane_loop')} |")
    p(f"| import 100 wells into one GeoPackage | ≤ 10 s | {whole(imp[0]) if imp else 'not measured (IMPORT=100)'} |")
    p("")
    p("Read the tables above against these; on a loaded machine compare CPU time ÷ cores as the lower")
    p("bound of the wall time an idle machine would give.")
    p("")
    p("## How the stages are fast, and where the time still goes")
    p("")
    p("- Radius filter and spacing: a sorted uniform grid, not the k-d tree (no slow case on")
    p("  axis-aligned floors and walls; cells with more than k points keep them all without a distance")
    p("  computation). The cell sort is a linear bucket sort (`filter::grid::sort_by_key`); the spacing")
    p("  estimate grids only the cells around its 4000 sample points. Open3D's legacy filter runs one")
    p("  radius search per point on its k-d tree and collects every neighbour.")
    p("- Voxel downsampling: the same bucket sort over the leaf keys, centroids in parallel, and the map")
    p("  back to every input point (which Open3D's `voxel_down_sample` does not build).")
    p("- RANSAC: hypotheses drawn sequentially from the seeded RNG (repeatable), scored in parallel on a")
    p("  fixed subset of at most 3000 candidates, candidates pre-selected by normal direction; the plane")
    p("  is then refined by least squares on all candidates. The wall planes run on the wall footprint")
    p("  only. Open3D scores every hypothesis on every remaining point.")
    p("- Readers stream into the columnar cloud (PLY binary: one pass over the bytes into the position")
    p("  column and the attribute columns, no per-point records).")
    p("- Contour and cables overlap: the cable stage's steps up to refinement, the partner search and the")
    p("  plausibility and ladder filters need no outline (`skeleton::prepare_cables`), so they run while the")
    p("  contour is extracted, on a one-thread pool of its own (on the shared pool a worker waiting for the")
    p("  footprint's parallel passes stole the cable fits' long jobs); growth, joining and the wall")
    p("  extension (`CablePrep::complete`) follow the contour. The footprint's distance transforms run")
    p("  the binary first pass as two sweeps down and up the columns, without transposes. Stage times in")
    p("  the reconstruction JSON are each stage's own time, so contour + cables can exceed their wall time.")
    def cable_share(n):
        w = rows.get(f"reconstruct {n}")
        o = rows.get(f"reconstruct --no-cables {n}")
        if not w or not o:
            return None
        cw = statistics.median(r["cpu_s"] for r in w)
        co = statistics.median(r["cpu_s"] for r in o)
        return 100.0 * (cw - co) / cw if cw > 0 else None

    shares = [(n, cable_share(n)) for n in [s for s in a.whole.split() if s]]
    shares = [f"{sh:.0f} % at {int(n):,} points" for n, sh in shares if sh is not None]
    if shares:
        p("- Where the time goes: the cables stage's share of the whole process's CPU time (`src/skeleton`,")
        p(f"  issue 4; the `--no-cables` rows against the others): {', '.join(shares)}.")
        p("  Its per-seed circle fits are the largest part (docs/algorithms/cables.md, Speed).")
    p("")
    print("\n".join(out))


if __name__ == "__main__":
    main()
