#!/usr/bin/env bash
# Benchmark: whole `delaycert certify` (bisection to 1e-4 s) against the same search written with
# CVXPY + Clarabel in Python (benches/certify_reference.py), on the Fig. 2 six-ship file and on
# 4-, 10- and 12-ship formations. Prints wall time, solves and the ratio.
#
# The Python peer is installed here, into a virtualenv under target/, never by the build or the
# test suite. Needs network access to PyPI the first time.
# Usage: benches/certify_vs_cvxpy.sh [--no-python]
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
bin=target/release/delaycert
python=1
[ "${1:-}" = "--no-python" ] && python=0
venv=target/bench-venv
if [ $python = 1 ] && [ ! -x $venv/bin/python ]; then
  python3 -m venv $venv
  $venv/bin/pip install --quiet cvxpy clarabel numpy
fi

# Formations for the size study: a directed ring with chords, every ship pinned with b = 0.8.
gen() { # gen N FILE
  python3 - "$1" "$2" <<'PY'
import json, sys
n, path = int(sys.argv[1]), sys.argv[2]
a = [[0.0] * n for _ in range(n)]
for i in range(n):
    a[i][(i - 1) % n] = 1.0          # ship i hears ship i-1
    if i % 3 == 0:
        a[i][(i + n // 2) % n] = 1.0  # a chord
for i in range(n):
    a[i][i] = 0.0
json.dump({"name": f"bench-ring-chords-{n}",
           "description": f"benchmark formation: directed ring of {n} with chords, uniform pinning",
           "graph": {"adjacency": a},
           "controller": {"eta1": 0.73, "eta2": 1.02, "pinning": 0.8}}, open(path, "w"))
PY
}
mkdir -p target/bench-topologies
for n in 10 12; do gen $n target/bench-topologies/ring-chords-$n.json; done

files="topologies/tao2025-fig2.json topologies/tao2025-case2-diamond.json target/bench-topologies/ring-chords-10.json target/bench-topologies/ring-chords-12.json"
printf '%-48s %10s %7s %10s %10s %7s %8s\n' file certified solves rust_s python_s solves ratio
for f in $files; do
  start=$(date +%s.%N)
  out=$($bin certify "$f" --format json --no-simulation || true)
  end=$(date +%s.%N)
  rust_s=$(echo "$end - $start" | bc -l)
  cert=$(echo "$out" | python3 -c 'import json,sys; r=json.load(sys.stdin); print(r["certified_delay"], r["search"]["solves"], r["exact"]["delay_margin"])')
  read -r c solves _margin <<< "$cert"
  if [ $python = 1 ]; then
    # The reference bisects on [0, 10] s, as a search without the exact margin must.
    ref=$($venv/bin/python benches/certify_reference.py "$f" 10.0)
    py_s=$(echo "$ref" | python3 -c 'import json,sys; print(json.load(sys.stdin)["wall_s"])')
    py_solves=$(echo "$ref" | python3 -c 'import json,sys; print(json.load(sys.stdin)["solves"])')
    ratio=$(echo "$py_s / $rust_s" | bc -l)
    printf '%-48s %10.5f %7d %10.3f %10.3f %7d %7.1fx\n' "$f" "$c" "$solves" "$rust_s" "$py_s" "$py_solves" "$ratio"
  else
    printf '%-48s %10.5f %7d %10.3f %10s %7s %8s\n' "$f" "$c" "$solves" "$rust_s" - - -
  fi
done
