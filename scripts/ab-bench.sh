#!/usr/bin/env bash
# Before/after figures on a noisy machine: alternates `scara bench realtime --cycles 1 --json`
# between two binaries A (before) and B (after), N rounds each, and prints per run
# `A|B p50 p99 max misses` (sample->command, us), then the medians, the B/A ratio of the median
# p50 and p99, and in how many pairs B was lower. Alternating in one hour keeps the host's drift
# out of the ratio.
#
#   scripts/ab-bench.sh OLD/scara NEW/scara [N]      (build each commit's binary in its own tree)
set -euo pipefail
A=$1; B=$2; N=${3:-10}
out=$(mktemp -d)
for i in $(seq 1 "$N"); do
  for tag in A B; do
    bin=$A; [ "$tag" = B ] && bin=$B
    "$bin" bench realtime --cycles 1 --json > "$out/$tag.$i.json" 2>/dev/null || true
    python3 - "$out/$tag.$i.json" "$tag" <<'PY' | tee -a "$out/rows"
import json, sys
txt = open(sys.argv[1]).read()
j = json.loads(txt[txt.index('{'):]) if '{' in txt else {}
l = j.get('latency_us') or j.get('summary', {}).get('latency_us') or {}
m = j.get('deadline_misses', j.get('summary', {}).get('deadline_misses'))
print(sys.argv[2], l.get('p50_us'), l.get('p99_us'), l.get('max_us'), m)
PY
  done
done
python3 - "$out/rows" <<'PY'
import statistics as st, sys
rows = [l.split() for l in open(sys.argv[1]) if l[:1] in 'AB' and 'None' not in l]
col = lambda tag, i: [float(r[i]) for r in rows if r[0] == tag]
for tag in 'AB':
    print(tag, 'runs', len(col(tag, 1)), 'p50 median %.1f us' % st.median(col(tag, 1)),
          'p99 median %.1f us' % st.median(col(tag, 2)), 'worst %.0f us' % max(col(tag, 3)))
a, b = col('A', 1), col('B', 1)
print('B/A p50 %.3f (B lower in %d of %d pairs); B/A p99 %.3f' % (
    st.median(b) / st.median(a), sum(y < x for x, y in zip(a, b)), len(a),
    st.median(col('B', 2)) / st.median(col('A', 2))))
PY
