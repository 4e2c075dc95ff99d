#!/bin/bash
# Runs COUNT seeds of a scene (default: the main scene, 2 s, the default settings) with
# `vibrobed run --json` and writes seeds.csv (one row per seed) and summary.txt: how many
# completed, how many the watchdog stopped, the largest watchdog gauge. Issue 9's target is
# 0 stops in 1000 main-scene seeds at 2 s (docs/reproduction.md, "Seeds").
#
#   bash scripts/seeds_study.sh [--first 1] [--count 1000] [--duration 2] [--jobs 2]
#        [--scene config/main_experiment.yaml] [--vibrobed PATH] --out DIR [-- --set k=v ...]
set -euo pipefail
first=1 count=1000 duration=2 jobs=2 scene=config/main_experiment.yaml out="" vb=""
while [ $# -gt 0 ]; do
  case "$1" in
    --first) first=$2; shift 2 ;;
    --count) count=$2; shift 2 ;;
    --duration) duration=$2; shift 2 ;;
    --jobs) jobs=$2; shift 2 ;;
    --scene) scene=$2; shift 2 ;;
    --vibrobed) vb=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --) shift; break ;;
    *) echo "seeds_study.sh: unknown argument '$1' (allowed: --first, --count, --duration, --jobs, --scene, --vibrobed, --out, -- extra run options)" >&2; exit 2 ;;
  esac
done
[ -n "$out" ] || { echo "seeds_study.sh: --out DIR is required" >&2; exit 2; }
here=$(cd "$(dirname "$0")/.." && pwd)
[ -n "$vb" ] || vb="$here/build-release/devel/bin/vibrobed"
[ -x "$vb" ] || { echo "seeds_study.sh: no vibrobed binary at $vb (build with scripts/build.sh or pass --vibrobed)" >&2; exit 2; }
mkdir -p "$out/json"
export vb scene duration out
extra=("$@")
export EXTRA="${extra[*]:-}"
run_one() {
  local s=$1
  # Exit status 2 is a watchdog stop: recorded in the JSON, not a failure of this script.
  # shellcheck disable=SC2086
  "$vb" run --scene "$scene" --seed "$s" --duration "$duration" --json $EXTRA \
    > "$out/json/$s.json.tmp" 2> "$out/json/$s.err" || true
  mv "$out/json/$s.json.tmp" "$out/json/$s.json"
}
export -f run_one
start=$(date +%s)
seq "$first" $((first + count - 1)) | xargs -P "$jobs" -I{} bash -c 'run_one {}'
end=$(date +%s)
python3 - "$out" "$first" "$count" "$duration" "$scene" "$((end - start))" "$EXTRA" <<'EOF'
import json, os, sys
out, first, count, duration, scene, wall, extra = sys.argv[1:8]
first, count = int(first), int(count)
rows, stopped, missing = [], [], []
for s in range(first, first + count):
    path = os.path.join(out, "json", f"{s}.json")
    try:
        j = json.load(open(path))
    except Exception:
        missing.append(s)
        continue
    rows.append((s, j["completed"], j["sim_time_s"], j["events"], j["max_disk_events_per_ms"],
                 j["wall_time_s"]))
    if not j["completed"]:
        stopped.append((s, j["sim_time_s"], j["error"][:160]))
with open(os.path.join(out, "seeds.csv"), "w") as f:
    f.write("seed,completed,sim_time_s,events,max_disk_events_per_ms,wall_time_s\n")
    for r in rows:
        f.write(",".join(str(x).lower() if isinstance(x, bool) else str(x) for x in r) + "\n")
gauges = [r[4] for r in rows]
with open(os.path.join(out, "summary.txt"), "w") as f:
    f.write(f"scene {scene}, seeds {first}-{first + count - 1}, {duration} s each, extra '{extra}'\n")
    f.write(f"completed {sum(1 for r in rows if r[1])} of {count}; stopped by the watchdog "
            f"{len(stopped)}; no output {len(missing)}\n")
    if gauges:
        worst = max(rows, key=lambda r: r[4])
        f.write(f"largest watchdog gauge {worst[4]} events of one disk within 1 ms (seed {worst[0]})\n")
    f.write(f"events total {sum(r[3] for r in rows)}, engine wall time {sum(r[5] for r in rows):.1f} s, "
            f"script wall time {wall} s\n")
    for s, t, err in stopped:
        f.write(f"stopped: seed {s} at t = {t} s: {err}\n")
    for s in missing:
        f.write(f"no output: seed {s}\n")
print(open(os.path.join(out, "summary.txt")).read(), end="")
sys.exit(1 if stopped or missing else 0)
EOF
