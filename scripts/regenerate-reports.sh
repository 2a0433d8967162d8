#!/usr/bin/env bash
# Regenerates reports/<name>.json from every topologies/<name>.json that certify accepts.
# Files that the loader rejects on purpose (the paper's printed Laplacian, the printed Case I
# spacing) get no report; their rejection is tested in tests/integration/model.rs.
# Usage: scripts/regenerate-reports.sh        (from anywhere; runs from the repository root)
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
bin=target/release/delaycert
rm -f reports/*.json
for f in topologies/*.json; do
  name=$(basename "$f" .json)
  set +e
  "$bin" certify "$f" --report "reports/$name.json" --format text > /dev/null 2> "/tmp/delaycert-$name.err"
  code=$?
  set -e
  case $code in
    0|1) echo "reports/$name.json  (exit $code)" ;;
    2)   echo "skipped $f: $(head -n 1 /tmp/delaycert-$name.err)"; rm -f "reports/$name.json" ;;
    *)   echo "FAILED $f (exit $code):"; cat "/tmp/delaycert-$name.err"; exit 1 ;;
  esac
done
