#!/bin/bash
# `vibrobed analyze` must use the UNWRAPPED intruder x: bags written here hold intruders that
# drift at a known speed v across the periodic seam many times (x_m wrapped into [0, W),
# x_unwrapped_m = x0 + v t). Their MSD is exactly v^2 t^2, and the OLS line of v^2 t^2 on a
# window [a, b] sampled symmetrically has slope v^2 (a + b), so D = v^2 (a + b) / 2. With the
# wrapped x the MSD would stay below W^2.
# Usage (CMake runs it from the repo root): bash test/cli/analyze_unwrap_test.sh VIBROBED_BINARY SCRATCH_DIR
set -eo pipefail
# shellcheck source=test/cli/lib.sh
source "$(dirname "$0")/lib.sh"
cli_test_setup analyze_unwrap_test "$@"
mkdir -p "$SCRATCH/bags"
# The generated Python messages live in the devel space of the binary (devel/bin/vibrobed).
DEVEL_PY=$(cd "$(dirname "$BIN")/.." && pwd)/lib/python3/dist-packages
[ -d "$DEVEL_PY/vibrobed/msg" ] || fail "no generated Python messages under $DEVEL_PY"

V=0.1       # drift speed [m/s]: 0.14 m over the 1.4 s life, about 3 widths of W = 30 d0
W=0.045     # container width [m] (the scene default 30 x 1.5 mm)
PYTHONPATH="$DEVEL_PY:$PYTHONPATH" /usr/bin/python3 - "$SCRATCH/bags" "$V" "$W" <<'PY' || fail "could not write the bags"
import math, sys
import rosbag, rospy
from vibrobed.msg import IntruderState
out, v, w = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
inserted = 0.6
for trial, (x0, sign) in enumerate([(0.01, 1), (0.03, -1), (0.0449, 1), (0.0001, -1)]):
    with rosbag.Bag(f"{out}/trial{trial}.bag", "w") as bag:
        for k in range(141):  # 100 Hz over the 1.4 s life
            t = k * 0.01
            xu = x0 + sign * v * t
            m = IntruderState()
            m.header.stamp = rospy.Time.from_sec(inserted + t)
            m.header.frame_id = "bed"
            m.present = True
            m.trial = trial
            m.x_m = xu - w * math.floor(xu / w)
            m.x_unwrapped_m = xu
            m.y_m = 0.02
            m.diameter_ratio = 7.0
            m.mass_ratio = 1.0
            m.bottom_height_m = 0.02 - 3.5 * 1.5e-3
            m.inserted_at_s = inserted
            bag.write("/vibrobed/intruder/state", m, m.header.stamp)
PY

rc=0
"$BIN" analyze "$SCRATCH/bags" --out "$SCRATCH/an" --fit-start 0.2 --fit-end 1.4 --bootstrap 50 \
  > "$SCRATCH/analyze.out" 2> "$SCRATCH/analyze.err" || rc=$?
[ "$rc" = 0 ] || { cat "$SCRATCH/analyze.err" >&2; fail "analyze exited with $rc"; }

# MSD at every sample n: v^2 (n dt)^2 (relative 1e-9; the t_s column carries the bags'
# nanosecond stamps).
awk -F, -v v="$V" '
  /^#/ { next }
  !h { for (i = 1; i <= NF; i++) col[$i] = i; h = 1; next }
  { t = n * 0.01; m = $col["msd_m2"]; want = v * v * t * t; n++
    if (t > 0 && (m - want > 1e-9 * want || want - m > 1e-9 * want)) { bad++; if (!shown++) print "t = " t ": msd " m ", want " want > "/dev/stderr" } }
  END { if (n != 141 || bad) exit 1 }' "$SCRATCH/an/msd.csv" || fail "msd.csv is not v^2 t^2 (wrapped x used?)"

# D = v^2 (0.2 + 1.4) / 2 (relative 1e-6: the stamps' nanosecond rounding).
awk -F, -v v="$V" '
  /^#/ { next }
  !h { for (i = 1; i <= NF; i++) col[$i] = i; h = 1; next }
  { d = $col["D_m2ps"]; want = v * v * 1.6 / 2; n++
    if (d - want > 1e-6 * want || want - d > 1e-6 * want) { print "D = " d ", want " want > "/dev/stderr"; exit 1 } }
  END { if (n != 1) exit 1 }' "$SCRATCH/an/diffusion.csv" || fail "diffusion.csv: D is not v^2 (a + b) / 2"
echo "analyze_unwrap_test: PASS"
