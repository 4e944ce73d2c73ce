#!/usr/bin/env bash
# LIGGGHTS 3.8 side by side with granula on the impact benchmark (issue 5, item 4).
# See README.md next to this script. Usage, from anywhere:
#
#   benches/peers/liggghts/run.sh [extra `granula impact` options, e.g. --t-end 5e-5]
#
# Environment: PACKING (default assets/packing_400g.csv), DT (default 1e-8 s, the same on
# both sides), OUT (default out/peers), SKIP_ONE_BALL=1 to skip the one-ball case,
# GRANULA_CPU=x86-64-v4 to run granula's AVX-512 build (README, "Instruction set"; built in
# target/x86-64-v4, and it refuses to start on a CPU without AVX-512F) instead of the default
# x86-64-v3 one.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../../.." && pwd)"
packing="${PACKING:-$root/assets/packing_400g.csv}"
dt="${DT:-1e-8}"
out="${OUT:-$root/out/peers}"

# 1. LIGGGHTS (Debian's liggghts 3.8.0) if missing: as root, no sudo.
source "$here/../install.sh"
install_if_missing liggghts liggghts

# 2. granula and the peer tool (the granula-peers crate in benches/peers), release build; the
#    peer tool runs granula itself in the one-ball case, so both come from the same build.
cd "$root"
if [ -n "${GRANULA_CPU:-}" ]; then
    echo "== building granula and granula-peers (release, target-cpu=$GRANULA_CPU)"
    RUSTFLAGS="-C target-cpu=$GRANULA_CPU" CARGO_TARGET_DIR="$root/target/$GRANULA_CPU" cargo build --release --quiet -p granula -p granula-peers
    bin="$root/target/$GRANULA_CPU/release"
else
    echo "== building granula and granula-peers (release)"
    cargo build --release --quiet -p granula -p granula-peers
    bin="$root/target/release"
fi
granula="$bin/granula"
# `cargo run --release -p granula-peers -- …`, without cargo in between.
peers="$bin/granula-peers"

# 3. granula on one core: the impact with the head force every step.
echo "== granula impact --threads 1 --dt $dt --packing $packing $*"
# The inner shell records the start and end times and then its own /proc stat after waiting
# for granula: its children's CPU time is granula's, which the comparison prints next to
# LIGGGHTS's (on a machine shared with other jobs the wall clock alone misleads).
bash -c 't0=$(date +%s.%N); "$@"; rc=$?; t1=$(date +%s.%N); { echo "$t0 $t1"; cat /proc/$$/stat; } > "$0/process_stat.txt"; exit $rc' "$out/granula" \
    "$granula" impact --packing "$packing" --dt "$dt" --threads 1 --out "$out/granula" "$@"

# 4. The equivalent LIGGGHTS deck (same balls, material, e, mu, dt, skin, steps; head as a
#    0.2 mm STL mesh written by granula), run serially, and the comparison with both ratios.
echo "== granula-peers liggghts: deck, LIGGGHTS run (serial), comparison"
"$peers" liggghts --granula "$out/granula" --work "$out/liggghts"

# 5. The one-ball case: one ball at 160 m/s onto a facet, an edge and a vertex of the head
#    mesh, LIGGGHTS and granula against Hertz.
if [ "${SKIP_ONE_BALL:-0}" != 1 ]; then
    echo "== granula-peers liggghts --one-ball"
    "$peers" liggghts --one-ball --dt "$dt" --work "$out/one_ball"
fi
echo "== outputs in $out (comparison.txt/json in $out/liggghts, one_ball.txt/json in $out/one_ball)"
