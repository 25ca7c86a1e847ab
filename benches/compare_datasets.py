"""Two gearsweep datasets of one study, column by column: where rows differ, and by how much.

    python3 benches/compare_datasets.py OLD/variants NEW/variants

Prints, for every float column that differs, the largest relative difference over the rows
(wall_s and the work counters left out), and for every other column the number of rows that
differ. Needs pyarrow. docs/performance.md's "where results changed" comes from it.
"""

import math
import sys

import pyarrow.parquet as pq

SKIPPED = {"wall_s", "rhs_evals", "steps", "rejected_steps", "events"}


def main(old, new):
    a, b = pq.read_table(old).to_pylist(), pq.read_table(new).to_pylist()
    assert len(a) == len(b), f"{len(a)} rows against {len(b)}"
    a.sort(key=lambda r: r["variant_index"])
    b.sort(key=lambda r: r["variant_index"])
    floats, others = {}, {}
    for x, y in zip(a, b):
        for c in x:
            if c in SKIPPED:
                continue
            u, v = x[c], y[c]
            if isinstance(u, float) and isinstance(v, float):
                if math.isnan(u) and math.isnan(v) or u == v:
                    continue
                floats[c] = max(floats.get(c, 0.0), abs(u - v) / max(abs(u), 1e-300))
            elif u != v:
                others[c] = others.get(c, 0) + 1
    for c, d in sorted(floats.items(), key=lambda kv: -kv[1]):
        print(f"{c:32} largest relative difference {d:.2e}")
    for c, n in sorted(others.items()):
        print(f"{c:32} differs in {n} of {len(a)} rows")
    if not floats and not others:
        print(f"the same {len(a)} rows")


if __name__ == "__main__":
    main(*sys.argv[1:3])
