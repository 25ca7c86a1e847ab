"""Study.dataset() (the Arrow C stream from the library's checked Dataset::open) against
pyarrow.parquet.read_table on the same files, at ROWS rows of a periodic study.

    python3 benches/python/dataset_handover.py [--rows 1000000] [--rounds 5] [--dir DIR]

Runs the study into DIR first if it is not there (about 2,000 variants a second on two
cores), then times both reads interleaved, ROUNDS each, and prints their medians and ratio.
"""

import argparse
import glob
import os
import pathlib
import platform
import statistics
import time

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
    times = {"Study.dataset()": [], "pyarrow.parquet.read_table": []}
    for _ in range(a.rounds):
        t = time.perf_counter()
        mine = study.dataset()
        times["Study.dataset()"].append(time.perf_counter() - t)
        t = time.perf_counter()
        theirs = pq.read_table(files)
        times["pyarrow.parquet.read_table"].append(time.perf_counter() - t)
    assert mine.num_rows == theirs.num_rows == a.rows
    assert mine.schema.remove_metadata() == theirs.schema.remove_metadata()
    print(f"{a.rows} rows x {mine.num_columns} columns, {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs")
    med = {k: statistics.median(v) for k, v in times.items()}
    for k, v in med.items():
        print(f"  {k:28} median {v:.3f} s of {a.rounds}")
    print(f"  ratio {med['Study.dataset()'] / med['pyarrow.parquet.read_table']:.2f}")


if __name__ == "__main__":
    main()
