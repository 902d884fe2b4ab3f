#!/usr/bin/env bash
# Compensation in two builds of the same code, timed in turn in one run: the x86-64 baseline
# and an AVX2/FMA build (default `-C target-cpu=x86-64-v3`). Builds calib's `compensate` bench
# (the generic chain) and robots' `kinematics` bench (the generated ZU18) twice (own target
# directories), then runs each build's `COMPENSATE_TIME` mode in alternation for ROUNDS rounds
# (default 9) and prints, per compensation, the median ns per call of each build and their
# ratio (AVX2 / baseline).
#
# Usage, from the workspace root: bash calib/benches/support/compare_builds.sh [ROUNDS] [CALLS]
set -euo pipefail
rounds=${1:-9}
calls=${2:-200000}
v3_flags=${V3_FLAGS:--C target-cpu=x86-64-v3}

build() { # build() TARGET_DIR RUSTFLAGS -> paths of the two bench executables
  RUSTFLAGS="$2" CARGO_TARGET_DIR="$1" cargo bench -p calib --bench compensate \
    -p robots --bench kinematics --no-run 2>&1 | sed -n 's/.*Executable .*(\(.*\)).*/\1/p'
}
base=$(build target/compare-baseline "")
v3=$(build target/compare-v3 "$v3_flags")

out=$(mktemp)
trap 'rm -f "$out"' EXIT
for ((r = 0; r < rounds; r++)); do
  for b in base v3; do
    exes=$base
    [ "$b" = v3 ] && exes=$v3
    for exe in $exes; do
      COMPENSATE_TIME=$calls "$exe" | sed "s/^/$b /" >>"$out"
    done
  done
done
echo "median of $rounds rounds, $calls calls each, 1024 random configurations (ns per call)"
awk '
  { v[$2, $1, ++n[$2, $1]] = $3; names[$2] = 1 }
  function median(name, b,   k, m, i, j, t, a) {
    m = n[name, b]
    for (i = 1; i <= m; i++) a[i] = v[name, b, i]
    for (i = 1; i <= m; i++) for (j = i + 1; j <= m; j++) if (a[j] < a[i]) { t = a[i]; a[i] = a[j]; a[j] = t }
    return (m % 2) ? a[(m + 1) / 2] : (a[m / 2] + a[m / 2 + 1]) / 2
  }
  END {
    printf "%-34s %10s %10s %7s\n", "", "baseline", "v3", "v3/base"
    for (name in names) {
      b = median(name, "base"); x = median(name, "v3")
      printf "%-34s %10.1f %10.1f %7.3f\n", name, b, x, x / b
    }
  }' "$out"
