#!/bin/bash
# launch-prefix for rostests: runs the node ("$@") and writes its exit status to FILE
# (tmp + rename, so a reader never sees a half-written file). Usage: exit_status.sh FILE CMD...
out=$1
shift
"$@"
rc=$?
echo "$rc" > "$out.tmp" && mv "$out.tmp" "$out"
exit "$rc"
