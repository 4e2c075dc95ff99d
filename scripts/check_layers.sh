#!/bin/bash
# Layering check: no source of the ROS-free layers (core, analysis, io, experiment) may include a
# ROS header or CLI11, directly or through another header. Debian installs ROS's headers into
# /usr/include, where any target finds them, so per-target include directories alone cannot
# make such an include fail: this asks the compiler (-M, from compile_commands.json) which
# headers each source really includes.
# Usage: bash scripts/check_layers.sh BUILD_DIR   (exit 1 and one line per offence when violated)
set -eo pipefail
BUILD=${1:?usage: check_layers.sh BUILD_DIR}
exec /usr/bin/python3 - "$BUILD" <<'PY'
import json, os, re, shlex, subprocess, sys
build = sys.argv[1]
db = json.load(open(os.path.join(build, "compile_commands.json")))
layers = ("/src/core/", "/src/analysis/", "/src/io/", "/src/experiment/")
# ROS headers (roscpp, rosbag, messages, the generated vibrobed messages) and CLI11.
bad = re.compile(r"/(ros|rosbag|rosbag_storage|roscpp|rosconsole|std_msgs|geometry_msgs|"
                 r"visualization_msgs|rosgraph_msgs|std_srvs|dynamic_reconfigure|CLI)/"
                 r"|/devel/include/|/vibrobed/[A-Z][A-Za-z]*\.h$")
checked, offences = 0, []
for entry in db:
    src = entry["file"]
    if not any(l in src for l in layers):
        continue
    args = entry["arguments"] if "arguments" in entry else shlex.split(entry["command"])
    out = []
    skip = False
    for a in args:
        if skip:
            skip = False
            continue
        if a == "-o":
            skip = True
            continue
        if a == "-c":
            continue
        out.append(a)
    out += ["-M", "-MG"]
    deps = subprocess.run(out, cwd=entry["directory"], capture_output=True, text=True)
    if deps.returncode != 0:
        offences.append(f"{src}: the compiler failed: {deps.stderr.strip().splitlines()[-1:]}")
        continue
    checked += 1
    for dep in deps.stdout.replace("\\\n", " ").split()[1:]:
        if bad.search(os.path.normpath(dep)):
            offences.append(f"{os.path.relpath(src)}: includes {dep}")
for o in offences:
    print("check_layers: " + o)
if checked == 0:
    print("check_layers: no core/analysis/io/experiment sources in compile_commands.json")
    sys.exit(1)
print(f"check_layers: {checked} sources of core, analysis, io and experiment checked, "
      f"{len(offences)} offence(s)")
sys.exit(1 if offences else 0)
PY
