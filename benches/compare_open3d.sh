#!/usr/bin/env bash
# wellbim vs Open3D, stage by stage, on the same files; whole-process times and peak memory; writes
# docs/performance.md. Not part of `cargo test` or `cargo bench`.
#
#   benches/compare_open3d.sh                      # 60k and 1M stage tables, whole process 60k/1M/10M
#   SIZES="1000000" WHOLE="" REPS=5 benches/compare_open3d.sh
#   IMPORT=100 benches/compare_open3d.sh          # also: import 100 sample wells into one GeoPackage
#
# Environment: WORK (scratch dir, default /tmp/wellbim-bench), VENV (Open3D venv, default
# $WORK/venv), REPS (runs per measurement, default 3; medians are reported), SIZES (point counts of the
# stage comparison), WHOLE (point counts of the whole-process runs), IMPORT (wells; 0 = skip),
# OUT (the report, default docs/performance.md), CARGO_TARGET_DIR, BUILD=0 (use the built binaries).
#
# Needs python3 with venv, /usr/bin/time, and Open3D's shared-library dependencies (libgl1, libgomp1,
# libusb-1.0-0: installed with apt-get when missing, through sudo when not root).
set -euo pipefail

ROOT=$(cd "$(dirname "$0")/.." && pwd)
WORK=${WORK:-/tmp/wellbim-bench}
VENV=${VENV:-$WORK/venv}
REPS=${REPS:-3}
SIZES=${SIZES-"60000 1000000"}
WHOLE=${WHOLE-"60000 1000000 10000000"}
IMPORT=${IMPORT:-0}
OUT=${OUT:-$ROOT/docs/performance.md}
TGT=${CARGO_TARGET_DIR:-$ROOT/target}
mkdir -p "$WORK"
log() { echo "[compare] $*" >&2; }

# --- Open3D ------------------------------------------------------------------------------------------
if ! "$VENV/bin/python" -c "import open3d" 2>/dev/null; then
    missing=()
    for lib in libGL.so.1 libgomp.so.1 libusb-1.0.so.0; do
        ldconfig -p | grep -q "$lib" || missing+=("$lib")
    done
    if [ ${#missing[@]} -gt 0 ]; then
        SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO=sudo
        log "installing Open3D's shared libraries (${missing[*]})"
        $SUDO apt-get install -y libgl1 libgomp1 libusb-1.0-0 >&2 ||
            { $SUDO apt-get update >&2 && $SUDO apt-get install -y libgl1 libgomp1 libusb-1.0-0 >&2; }
    fi
    log "creating $VENV with open3d and numpy"
    python3 -m venv "$VENV"
    "$VENV/bin/pip" install -q open3d numpy >&2
fi
PY="$VENV/bin/python"

# --- wellbim -----------------------------------------------------------------------------------------
if [ "${BUILD:-1}" != 0 ]; then
    log "building wellbim (release) and examples/stage_times"
    (cd "$ROOT" && cargo build --release --bin wellbim --example stage_times >&2)
fi
BIN="$TGT/release/wellbim"
STAGES="$TGT/release/examples/stage_times"

sample() { # $1 = points → path of the PLY (generated once per size and seed)
    local dir="$WORK/cross-$1"
    if [ ! -f "$dir/cross-s1.ply" ]; then
        log "wellbim sample --kind cross --seed 1 --points $1"
        "$BIN" sample --kind cross --seed 1 --points "$1" -o "$dir" -q
    fi
    echo "$dir/cross-s1.ply"
}

# --- stage comparison --------------------------------------------------------------------------------
cmp_files=()
for n in $SIZES; do
    ply=$(sample "$n")
    log "wellbim stages on $n points"
    "$STAGES" "$ply" --reps "$REPS" > "$WORK/wellbim-$n.json"
    read -r radius nb voxel dist iters < <("$PY" -c "import json,sys; p=json.load(open(sys.argv[1]))['params']; \
print(p['radius'], p['nb_points'], p['voxel'], p['dist'], p['ransac_iterations'])" "$WORK/wellbim-$n.json")
    ror_reps=$REPS; [ "$n" -ge 500000 ] && ror_reps=1   # Open3D's radius filter takes a minute at 1M
    log "Open3D stages on $n points (radius $radius, nb $nb, voxel $voxel, dist $dist, iters $iters)"
    "$PY" "$ROOT/benches/open3d_stages.py" --ply "$ply" --radius "$radius" --nb-points "$nb" \
        --voxel "$voxel" --dist "$dist" --iters "$iters" --reps "$REPS" --ror-reps "$ror_reps" \
        > "$WORK/open3d-$n.json"
    cmp_files+=("$n")
done

# --- whole process -----------------------------------------------------------------------------------
timev() { # $1 = label, rest = command; appends one JSON line per run to $WORK/whole.jsonl
    local label=$1; shift
    local rc=0
    /usr/bin/time -v "$@" > /dev/null 2> "$WORK/time.txt" || rc=$?
    if [ "$rc" -ne 0 ]; then grep -v '^\s' "$WORK/time.txt" >&2 || true; label="$label (exit $rc)"; fi
    "$PY" - "$label" "$WORK/time.txt" >> "$WORK/whole.jsonl" <<'EOF'
import json, re, sys
t = open(sys.argv[2]).read()
def f(pat):
    m = re.search(pat, t)
    return m.group(1) if m else "0"
wall = f(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): (\S+)").split(":")
secs = sum(float(x) * 60 ** i for i, x in enumerate(reversed(wall)))
print(json.dumps({"label": sys.argv[1], "wall_s": secs,
                  "cpu_s": float(f(r"User time \(seconds\): (\S+)")) + float(f(r"System time \(seconds\): (\S+)")),
                  "rss_mb": int(f(r"Maximum resident set size \(kbytes\): (\d+)")) / 1024}))
EOF
    return "$rc"
}
: > "$WORK/whole.jsonl"
for n in $WHOLE; do
    if [ "$n" -ge 5000000 ] && [ ! -f "$WORK/cross-$n/cross-s1.ply" ]; then
        log "timing the $n-point sample generation"
        timev "sample $n" "$BIN" sample --kind cross --seed 1 --points "$n" -o "$WORK/cross-$n" -q
    fi
    ply=$(sample "$n")
    for _ in $(seq "$REPS"); do
        log "wellbim reconstruct $n points"
        timev "reconstruct $n" "$BIN" --json -q reconstruct "$ply"
        timev "reconstruct --no-cables $n" "$BIN" --json -q reconstruct "$ply" --no-cables
    done
done
for n in $WHOLE; do
    log "accuracy against the truth at $n points (examples/stage_times --truth)"
    "$STAGES" "$WORK/cross-$n/cross-s1.ply" --reps 1 --truth "$WORK/cross-$n/cross-s1.truth.json" \
        > "$WORK/accuracy-$n.json"
done
if [ "$IMPORT" -gt 0 ]; then
    # IMPORT wells of every kind (`sample --all`, seeds 1, 2, ...), each placed 50 m east of the last.
    net="$WORK/wells-$IMPORT"
    mkdir -p "$net"
    seed=1
    while [ "$(ls "$net"/*.ply 2>/dev/null | wc -l)" -lt "$IMPORT" ]; do
        "$BIN" sample --all --seed "$seed" -o "$net" -q
        seed=$((seed + 1))
    done
    mapfile -t scans < <(ls "$net"/*.ply | head -n "$IMPORT")
    georef=()
    for i in "${!scans[@]}"; do georef+=(--origin "$((500000 + 50 * i)),3400000,20" --yaw 0); done
    for _ in $(seq "$REPS"); do
        rm -f "$WORK/wells.gpkg"
        log "wellbim import $IMPORT wells"
        timev "import $IMPORT" "$BIN" import "${scans[@]}" --db "$WORK/wells.gpkg" --crs EPSG:4547 \
            "${georef[@]}" || log "import reported failures (see above)"
    done
fi

# --- report ------------------------------------------------------------------------------------------
"$PY" "$ROOT/benches/perf_report.py" --work "$WORK" --sizes "${cmp_files[*]:-}" --whole "$WHOLE" > "$OUT"
log "wrote $OUT"
cat "$OUT"
