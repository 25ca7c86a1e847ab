"""Study.dataset() (the Arrow C stream from the library's checked Dataset::open) against
pyarrow.parquet.read_table on the same files, at ROWS rows of a periodic study.

    python3 benches/python/dataset_handover.py [--rows 1000000] [--rounds 5] [--dir DIR]

Runs the study into DIR first if it is not there (about 2,000 variants a second on two
cores), then times both reads interleaved, ROUNDS each, and prints their medians and ratio,
and the two halves of Study.dataset(): the checked read (Study.arrow(), Dataset::open) and
the hand-over to pyarrow (pyarrow.table of it, the Arrow C stream).
"""

import argparse
import glob
import os
import pathlib
import platform
import statistics
import time

import pyarrow as pa
import pyarrow.parquet as pq

import gearsweep as gs

STUDY = """
[study]
name = "handover"
seed = 5
[[axis]]
key = "shaft1.stiffness"
from = 4.1e3
to = 16.4e3
[[axis]]
key = "mesh.stiffness"
from = 2.31e6
to = 9.24e6
[sampling]
method = "lhs"
samples = {rows}
[analysis]
steady_state = "periodic"
stability = "none"
speed_range_rpm = [780.0, 860.0]
[output]
dir = "{out}"
chunk_size = 50000
"""


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--rows", type=int, default=1_000_000)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--dir", default="results/bench-handover")
    a = ap.parse_args()
    root = pathlib.Path(a.dir).resolve()
    root.mkdir(parents=True, exist_ok=True)
    path = root / f"handover-{a.rows}.toml"
    out = root / f"data-{a.rows}"
    path.write_text(STUDY.format(rows=a.rows, out=out))
    study = gs.Study.load(path)
    if not (out / "manifest.json").exists() or len(study.arrow(complete=False)) < a.rows:
        t = time.perf_counter()
        study.run(resume=out.exists(), progress=True)
        print(f"ran {a.rows} variants in {time.perf_counter() - t:.0f} s")
    files = sorted(glob.glob(str(out / "variants" / "*.parquet")))
    names = ["Study.dataset()", "pyarrow.parquet.read_table", "  of which Study.arrow()", "  and pyarrow.table(it)"]
    times = {n: [] for n in names}
    for _ in range(a.rounds):
        t = time.perf_counter()
        mine = study.dataset()
        times[names[0]].append(time.perf_counter() - t)
        del mine
        t = time.perf_counter()
        theirs = pq.read_table(files)
        times[names[1]].append(time.perf_counter() - t)
        del theirs
        t = time.perf_counter()
        variants = study.arrow()
        times[names[2]].append(time.perf_counter() - t)
        t = time.perf_counter()
        mine = pa.table(variants)
        times[names[3]].append(time.perf_counter() - t)
        # Each read starts with no other table held, as a user's first read does.
        del variants, mine
    mine, theirs = study.dataset(), pq.read_table(files)
    assert mine.num_rows == theirs.num_rows == a.rows
    assert mine.schema.remove_metadata() == theirs.schema.remove_metadata()
    print(f"{a.rows} rows x {mine.num_columns} columns, {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs")
    med = {k: statistics.median(v) for k, v in times.items()}
    for k, v in med.items():
        print(f"  {k:28} median {v:.3f} s of {a.rounds}")
    print(f"  ratio {med[names[0]] / med[names[1]]:.2f}")


if __name__ == "__main__":
    main()
