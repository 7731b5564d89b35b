#!/bin/sh
# Runs one fuzz target, seeded with the shipped files (copied into env/fuzz/corpus/TARGET, which
# git ignores), for 1,000,000 executions or SECONDS (default 600), whichever comes first, under a
# 2 GB memory limit and a 10 s limit per input. Needs the nightly toolchain and cargo-fuzz (and
# numpy in $PYTHON, default python3, for the npz seed).
#
#     env/fuzz/run.sh TARGET [SECONDS]     # TARGET: ply stl obj npz scene urdf
#
# Inputs are cut to 8 kB (-max_len): headers, counts and the first items are where the bounds
# are, and whole shipped meshes (up to 130 kB) ran at 1,300 inputs/s instead of thousands.
# A crash, hang or out-of-memory stops the run and leaves the input in env/fuzz/artifacts/TARGET.
set -eu
target=$1
secs=${2:-600}
root=$(cd "$(dirname "$0")/../.." && pwd)
seeds=$root/env/fuzz/corpus/$target
mkdir -p "$seeds"
case $target in
ply) cp "$root"/scenes/default/meshes/*.ply "$seeds" ;;
stl) cp "$root"/scenes/grippers/*/*/meshes/*.stl "$seeds" ;;
obj) cp "$root"/scenes/grippers/*/meshes/*.obj "$seeds" ;;
scene) cp "$root"/scenes/default/*.json "$seeds" ;;
urdf) cp "$root"/scenes/grippers/*/*.urdf "$seeds" ;;
npz)
    # A small observation in the layout `r2s2r observe` writes (numpy's savez: the same zip).
    "${PYTHON:-python3}" - "$seeds/observation.npz" <<'PY'
import sys
import numpy as np
k, h, w = 2, 6, 8
np.savez(sys.argv[1], format_version=np.int64(1), depth=np.ones((k, h, w), np.float32),
         masks=np.zeros((k, h, w), np.uint16),
         intrinsics=np.tile(np.array([[6.0, 0, 4], [0, 6.0, 3], [0, 0, 1]]), (k, 1, 1)),
         extrinsics=np.tile(np.eye(4), (k, 1, 1)))
PY
    ;;
*) echo "unknown target $target (ply stl obj npz scene urdf)" >&2; exit 2 ;;
esac
cd "$root/env/fuzz"
exec cargo +nightly fuzz run -O ${FUZZ_TARGET_DIR:+--target-dir "$FUZZ_TARGET_DIR"} "$target" "$seeds" -- \
    -rss_limit_mb=2048 -timeout=10 -runs=1000000 -max_total_time="$secs" -max_len=8192 -print_final_stats=1
