#!/usr/bin/env bash
# LAMMPS (Debian's `lammps`, 29 Sep 2021 update 2, GRANULAR package) side by side with granula
# on the impact benchmark, the rod exact in both. See README.md next to this script. Usage:
#
#   benches/peers/lammps/run.sh
#
# Environment: PACKING (default assets/packing_400g.csv), DT (default 1e-8 s, the same on both
# sides), OUT (default out/peers_lammps), GRANULA_OUT=DIR to reuse a finished
# `granula impact --threads 1` run in DIR instead of running it again, SKIP_ONE_BALL=1 to skip
# the one-ball check of LAMMPS's wall stiffness (2 s).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../../.." && pwd)"
packing="${PACKING:-$root/assets/packing_400g.csv}"
dt="${DT:-1e-8}"
out="${OUT:-$root/out/peers_lammps}"
mkdir -p "$out/lammps"

# 1. LAMMPS if missing: as root, no sudo.
source "$here/../install.sh"
install_if_missing lmp lammps

# 2. granula and the peer tool (the granula-peers crate in benches/peers), release build.
cd "$root"
echo "== building granula and granula-peers (release)"
cargo build --release --quiet -p granula -p granula-peers
granula="$root/target/release/granula"
# `cargo run --release -p granula-peers -- …`, without cargo in between.
peers="$root/target/release/granula-peers"

# 3. granula on one core (or a finished run).
if [ -n "${GRANULA_OUT:-}" ]; then
    granula_out="$GRANULA_OUT"
    echo "== reusing the granula run in $granula_out"
else
    granula_out="$out/granula"
    echo "== granula impact --threads 1 --dt $dt --packing $packing"
    "$granula" impact --packing "$packing" --dt "$dt" --threads 1 --out "$granula_out"
fi

# 4. The balls as a data file (the one `granula-peers liggghts` writes; LAMMPS reads it as
#    atom_style sphere), the LAMMPS deck, the serial LAMMPS run and the comparison.
echo "== data file (granula-peers liggghts --deck-only), LAMMPS deck, LAMMPS run (serial)"
"$peers" liggghts --granula "$granula_out" --work "$out/liggghts_deck" --deck-only >/dev/null
cp "$out/liggghts_deck/data.balls" "$out/lammps/data.balls"
"$peers" lammps deck "$granula_out" "$out/lammps"
(cd "$out/lammps" && lmp -in in.impact -log log.lammps > screen.txt)
"$peers" lammps compare "$granula_out" "$out/lammps" | tee "$out/lammps/comparison.txt"

# 5. One ball onto a plane and a sphere region, elastic, the wall's E as given and divided by
#    1 + nu, against Hertz: why the deck divides it.
if [ "${SKIP_ONE_BALL:-0}" != 1 ]; then
    echo "== one ball onto LAMMPS wall regions"
    mkdir -p "$out/one_ball"
    "$peers" lammps one-ball "$out/one_ball" | tee "$out/one_ball/one_ball.txt"
fi
