#!/bin/bash
# `vibrobed analyze` on damaged bags (issue 10 part 3): over a few hundred seeded mutants of
# real bags (bit flips, truncations, swapped records) no run ends by a signal; a bag of an
# experiment folder that fails its manifest checksum is skipped and listed with the reason
# (rosbag never parses it), --strict makes that exit 1; the report folder is replaced whole.
# Usage (CMake runs it from the repo root): bash test/cli/analyze_fuzz_integrity_test.sh VIBROBED_BINARY SCRATCH_DIR
set -eo pipefail
# shellcheck source=test/cli/lib.sh
source "$(dirname "$0")/lib.sh"
cli_test_setup analyze_fuzz_integrity_test "$@"
EXP=$SCRATCH/exp
"$BIN" experiment --scene config/main_experiment.yaml --trials 2 --diameters 1,3 --masses 1 \
  --duration 0.8 --seed 5 --jobs 2 --set collapse.model=tc --set collapse.tc_s=1e-5 \
  --set collapse.v_rebound_mps=1e-2 --out "$EXP" > /dev/null 2> "$SCRATCH/exp.err" ||
  { tail -3 "$SCRATCH/exp.err" >&2; fail "experiment failed"; }
mapfile -t BAGS < <(find "$EXP/bags" -name '*.bag' | sort)
[ "${#BAGS[@]}" = 4 ] || fail "expected 4 bags, got ${#BAGS[@]}"

# 1. The clean folder: nothing skipped.
"$BIN" analyze "$EXP" --out "$SCRATCH/an" --bootstrap 0 > "$SCRATCH/an.out" 2> "$SCRATCH/an.err" ||
  { cat "$SCRATCH/an.err" >&2; fail "analyze of clean bags failed"; }
! grep -q SKIPPED "$SCRATCH/an.out" || fail "clean bags skipped: $(grep -A3 SKIPPED "$SCRATCH/an.out")"

# 2. One bit flipped in a manifest-listed bag: skipped for its checksum, the rest analysed.
python3 - "${BAGS[1]}" <<'PY'
import sys
p = sys.argv[1]
b = bytearray(open(p, 'rb').read())
b[len(b) // 2] ^= 0x10
open(p, 'wb').write(b)
PY
"$BIN" analyze "$EXP" --out "$SCRATCH/an" --bootstrap 0 > "$SCRATCH/an.out" 2> "$SCRATCH/an.err" ||
  fail "analyze with one damaged bag failed: $(tail -2 "$SCRATCH/an.err")"
grep -q "SKIPPED 1 file" "$SCRATCH/an.out" || fail "no SKIPPED line in the report"
grep -qF "${BAGS[1]}: SHA-256 or size differs from" "$SCRATCH/an/report.txt" ||
  fail "report.txt does not name the bag and its reason: $(grep -A2 SKIPPED "$SCRATCH/an/report.txt")"
grep -q "bags: 4 " "$SCRATCH/an/report.txt" || fail "report is not the new one"
rc=0
"$BIN" analyze "$EXP" --out "$SCRATCH/an_strict" --strict > /dev/null 2> "$SCRATCH/strict.err" || rc=$?
[ "$rc" = 1 ] || fail "--strict exited $rc, expected 1"
grep -q -- "--strict: 1 of 4 file(s) failed the integrity check" "$SCRATCH/strict.err" || fail "strict message: $(cat "$SCRATCH/strict.err")"
[ ! -e "$SCRATCH/an_strict" ] || fail "--strict error left an output folder"
ls -d "$SCRATCH"/an*.tmp-* 2> /dev/null && fail "a temporary output folder was left"

# 3. Mutants without a manifest (the structural check decides), in batches of 25 per run.
python3 - "$SCRATCH/mut" "${BAGS[0]}" "${BAGS[2]}" "${BAGS[3]}" <<'PY'
import os, random, struct, sys
out, srcs = sys.argv[1], sys.argv[2:]
rng = random.Random(20261215)
def records(b):
    """(start, end) of top-level records after the magic."""
    p, r = 13, []
    while p + 4 <= len(b):
        h = struct.unpack_from('<I', b, p)[0]
        if p + 4 + h + 4 > len(b): break
        d = struct.unpack_from('<I', b, p + 4 + h)[0]
        e = p + 8 + h + d
        if e > len(b): break
        r.append((p, e)); p = e
    return r
n = 0
for batch in range(12):
    d = os.path.join(out, 'b%02d' % batch)
    os.makedirs(d)
    for i in range(25):
        b = bytearray(open(rng.choice(srcs), 'rb').read())
        kind = rng.choice(['flip', 'flip', 'flip_header', 'truncate', 'swap', 'length'])
        if kind == 'flip':
            for _ in range(rng.randint(1, 8)):
                b[rng.randrange(len(b))] ^= 1 << rng.randrange(8)
        elif kind == 'flip_header':  # the bag header and the index: where lengths live
            pos = rng.choice([rng.randrange(13, 4200), rng.randrange(len(b) - 600, len(b))])
            b[pos] ^= 1 << rng.randrange(8)
        elif kind == 'truncate':
            b = b[:rng.randrange(len(b))]
        elif kind == 'swap':
            r = records(b)
            i1, i2 = sorted(rng.sample(range(len(r)), 2))
            (s1, e1), (s2, e2) = r[i1], r[i2]
            b = b[:s1] + b[s2:e2] + b[e1:s2] + b[s1:e1] + b[e2:]
        else:  # a record length field set to a large value
            r = records(b)
            s, e = rng.choice(r)
            struct.pack_into('<I', b, s, rng.choice([0xFFFFFFFF, 0x7FFFFFFF, e - s + 1, 3]))
        open(os.path.join(d, 'm%03d_%s.bag' % (i, kind)), 'wb').write(bytes(b))
        n += 1
print(n)
PY
signals=0
skipped=0
for d in "$SCRATCH"/mut/b*; do
  rc=0
  timeout -s KILL 60 "$BIN" analyze "$d" "${BAGS[0]}" --out "$d.an" --bootstrap 0 > "$d.out" 2> "$d.err" || rc=$?
  if [ "$rc" -ge 128 ]; then
    echo "analyze ended by signal $((rc - 128)) on $d" >&2
    signals=$((signals + 1))
  elif [ "$rc" != 0 ]; then
    echo "analyze exited $rc on $d: $(tail -1 "$d.err")" >&2
    signals=$((signals + 1))
  fi
  skipped=$((skipped + $(grep -c '^analyze: skipped:' "$d.err" || true)))
done
echo "analyze_fuzz_integrity_test: 300 mutants in 12 runs, $skipped skipped, $signals bad runs"
[ "$signals" = 0 ] || fail "$signals analyze run(s) ended by a signal or an error"
[ "$skipped" -ge 100 ] || fail "only $skipped of 300 mutants skipped: the checks catch too little"
