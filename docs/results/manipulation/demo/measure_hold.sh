#!/bin/bash
# The measurement behind the demo's hold setting (docs/manipulation_controller.md), output in
# hold_measurement.txt next to this file. Usage: bash measure_hold.sh F GAMMA (SEEDS="1 2 3").
# config/manipulation_demo.yaml runs free (10 Hz, Gamma 3.6) until 4 s, then (F, GAMMA) until
# 12 s; prints each intruder's net x displacement over 1-4 s (free) and its net and RMS
# displacement over 5-12 s (hold, from its x at 5 s), from the trajectory CSV, which holds the
# first intruder of the scene: a second scene with B listed first gives B's path.
cd "$(dirname "$0")/../../../.."
export PATH=/usr/bin:/bin:$PATH
f=$1; g=$2
for s in ${SEEDS:-1 2 3 4}; do
  sc=/tmp/ctrl_hold_${f}_${g}.yaml
  { cat config/manipulation_demo.yaml; echo "vibration:"; echo "  protocol:"; echo "    - {at_s: 4.0, frequency_hz: $f, gamma: $g}"; } > $sc
  # B first in a second scene so the CSV gives B's path
  sed -e 's/^  - {diameter_ratio: 11, mass_ratio: 8, x_d0: 15, insert_time_s: 0.6}/  - {diameter_ratio: 3, mass_ratio: 1, x_d0: 45, insert_time_s: 0.6}\n  - {diameter_ratio: 11, mass_ratio: 8, x_d0: 15, insert_time_s: 0.6}/' \
      -e '0,/^  - {diameter_ratio: 3, mass_ratio: 1, x_d0: 45, insert_time_s: 0.6}$/!{/^  - {diameter_ratio: 3, mass_ratio: 1, x_d0: 45, insert_time_s: 0.6}$/d}' $sc > ${sc%.yaml}_b.yaml
  for which in a b; do
    scene=$sc; [ $which = b ] && scene=${sc%.yaml}_b.yaml
    /usr/bin/time -f "%e" -o /tmp/ctrl_t.txt build-release/devel/bin/vibrobed run --scene $scene --duration 12 --seed $s \
      --snapshot-every 0 --trajectory-csv /tmp/ctrl_h.csv --json > /tmp/ctrl_h.json 2>/dev/null
    python3 - $f $g $s $which <<'PY'
import sys, math
f,g,s,w=sys.argv[1:]
W=0.09; d0=0.0015
xs=[]
for line in open('/tmp/ctrl_h.csv'):
    p=line.strip().split(',')
    if len(p)>3 and p[1]=='intruder': xs.append((float(p[0]),float(p[3])))
# unwrap
u=[]; prev=None; off=0
for t,x in xs:
    if prev is not None:
        if x-prev>W/2: off-=W
        elif x-prev<-W/2: off+=W
    prev=x; u.append((t,x+off))
def at(T): return min(u,key=lambda p:abs(p[0]-T))[1]
free=(at(4.0)-at(1.0))/d0
hold=(at(12)-at(5))/d0
hold_rms=math.sqrt(sum((x-at(5))**2 for t,x in u if t>=5)/max(1,len([1 for t,x in u if t>=5])))/d0
wall=open('/tmp/ctrl_t.txt').read().strip()
print(f"hold f {f} G {g} seed {s} intruder {w.upper()}: free 1-4 s {free:+.1f} d0, hold 5-12 s net {hold:+.1f} d0 rms {hold_rms:.1f} d0, wall {wall} s")
PY
  done
done
