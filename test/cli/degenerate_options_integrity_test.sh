#!/bin/bash
# Degenerate options (issue 10 part 4): each is refused with exit 1 and one line naming the
# option and what is allowed, within a few seconds (timeout: no hang), never by a signal.
# Usage (CMake runs it from the repo root): bash test/cli/degenerate_options_integrity_test.sh VIBROBED_BINARY SCRATCH_DIR
set -eo pipefail
# shellcheck source=test/cli/lib.sh
source "$(dirname "$0")/lib.sh"
cli_test_setup degenerate_options_integrity_test "$@"
fails=0
# refused EXPECTED_TEXT ARGS...: exit 1 in <= 20 s, stderr holds EXPECTED_TEXT, stdout empty.
refused() {
  local want=$1
  shift
  local rc=0
  timeout -s KILL 20 "$BIN" "$@" > "$SCRATCH/out" 2> "$SCRATCH/err" || rc=$?
  if [ "$rc" != 1 ] || ! grep -qF -- "$want" "$SCRATCH/err" || [ -s "$SCRATCH/out" ]; then
    echo "degenerate_options_integrity_test: FAIL: '$*' exited $rc (want 1 with '$want'):" >&2
    head -3 "$SCRATCH/err" >&2
    fails=$((fails + 1))
  elif [ "$(grep -c . "$SCRATCH/err")" -gt 3 ]; then
    echo "degenerate_options_integrity_test: FAIL: '$*': more than a short error:" >&2
    cat "$SCRATCH/err" >&2
    fails=$((fails + 1))
  else
    echo "ok ($rc): $* -> $(grep -F -- "$want" "$SCRATCH/err" | head -1)"
  fi
}
S=(--scene config/main_experiment.yaml)
refused "--check-every 1e-300: 2e+300 checks over 2 s; at most 10000000" run "${S[@]}" --check-every 1e-300
refused "--snapshot-every 1e-300" run "${S[@]}" --trajectory-csv "$SCRATCH/t.csv" --snapshot-every 1e-300
refused "--duration: 'nan' is not a finite number > 0" run "${S[@]}" --duration nan
refused "--duration: 'inf' is not a finite number > 0" run "${S[@]}" --duration inf
refused "--check-every: 'nan' is not a finite number >= 0" run "${S[@]}" --check-every nan
refused "--seed: '-1' is not an integer in 0..18446744073709551615" run "${S[@]}" --seed -1
refused "--seed: '18446744073709551616' is not an integer" run "${S[@]}" --seed 18446744073709551616
refused "--seed: '1.5' is not an integer" run "${S[@]}" --seed 1.5
refused "--trajectory-csv: empty path" run "${S[@]}" --trajectory-csv ''
refused "--bin-d0 1e-300: 1e+302 bins" wavelength --out "$SCRATCH/wl" --bin-d0 1e-300
refused "--bin-d0: 'nan' is not a finite number > 0" wavelength --out "$SCRATCH/wl" --bin-d0 nan
refused "--sample-dt 1e-300" wavelength --out "$SCRATCH/wl" --sample-dt 1e-300
refused "--duration: 'nan' is not a finite number > 0" wavelength --out "$SCRATCH/wl" --duration nan
refused "--seed: '-1' is not an integer" wavelength --out "$SCRATCH/wl" --seed -1
refused "--out: empty path" wavelength --out ''
refused "--out: empty path" analyze "$SCRATCH" --out ''
# A large seed is taken whole, not clamped: 2^64-1 and 2^63 give different runs.
a=$(timeout 60 "$BIN" run "${S[@]}" --duration 0.05 --seed 18446744073709551615 --json --set intruder.enabled=false)
b=$(timeout 60 "$BIN" run "${S[@]}" --duration 0.05 --seed 9223372036854775808 --json --set intruder.enabled=false)
c=$(timeout 60 "$BIN" run "${S[@]}" --duration 0.05 --seed 9223372036854775807 --json --set intruder.enabled=false)
if [ "$a" = "$b" ] || [ "$b" = "$c" ]; then
  echo "degenerate_options_integrity_test: FAIL: seeds above INT64_MAX give the same run (clamped)" >&2
  fails=$((fails + 1))
fi
[ "$fails" = 0 ] || { echo "degenerate_options_integrity_test: $fails failure(s)" >&2; exit 1; }
echo "degenerate_options_integrity_test: all refused cleanly"
