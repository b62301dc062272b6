#!/usr/bin/env bash
# Byte-identity check: run a fixed set of hpdc commands and write each
# command's stdout and exit code to OUT/NNN. Diff two OUT directories to
# see whether a change altered any output (README, "Identity").
#
#   scripts/identity.sh BIN OUT [PROFILE]
#
# PROFILE (default: the binary's default) is passed as `--profile P` to
# every `run`. Seeds are fixed; the set covers every shipped example and
# every user-style fixture domain, known and learned conditions, and the
# options people compare.
set -u
bin=$1; out=$2; profile=${3:-}
root=$(cd "$(dirname "$0")/.." && pwd)
mkdir -p "$out"
prof=(); [ -n "$profile" ] && prof=(--profile "$profile")
n=0
mask='s/("[a-z_]*time_s": )[-0-9.e+]+/\1T/; s/(planning time: ).*/\1T/'
one() {
  n=$((n + 1)); f=$(printf '%s/%03d' "$out" "$n")
  echo "$*" > "$f.cmd"
  # Timings are masked: they differ on every run.
  (cd "$root" && timeout 300 "$bin" "$@" 2>/dev/null | sed -E "$mask" > "$f"
   echo "rc=${PIPESTATUS[0]}" >> "$f")
}
for d in examples/crafting.hpd examples/baking.hpd examples/drawer.hpd \
         examples/random100-any.hpd tests/fixtures/domains/*.hpd; do
  one run "$d" "${prof[@]}" --json --seed 1
  one run "$d" "${prof[@]}" --json --seed 2 --learn-conditions
  one run "$d" "${prof[@]}" --json --seed 3 --learn-conditions --condition-learner version-space
done
one run examples/random100-all.hpd "${prof[@]}" --json --seed 1
one run examples/random100-all.hpd "${prof[@]}" --json --seed 1 --learn-conditions
one run examples/crafting.hpd "${prof[@]}" --json --runs 5 --learn-conditions
one run examples/crafting.hpd "${prof[@]}" --json --runs 5 --learn-conditions --condition-learner omp-gmm
one run examples/baking.hpd "${prof[@]}" --json --runs 3 --learn-conditions --advance settled
one run examples/crafting.hpd "${prof[@]}" --seed 4 --learn-conditions
one run examples/crafting.hpd "${prof[@]}" --json --seed 5 --tight-refinement
one run examples/crafting.hpd "${prof[@]}" --json --seed 6 --planner regression
one run examples/baking.hpd "${prof[@]}" --json --seed 7 --learn-conditions --explore probe
echo "$n commands -> $out"
