"""Shared fixtures: the command-line binary the Python answers are checked against, and a
small study written into a temporary folder."""

import os
import pathlib
import subprocess
import json

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def binary():
    """The release binary the answers are checked against (GEARSWEEP_BIN, else
    target/release/gearsweep)."""
    path = os.environ.get("GEARSWEEP_BIN", str(ROOT / "target" / "release" / "gearsweep"))
    if not pathlib.Path(path).exists():
        pytest.fail(f"no gearsweep binary at {path}: cargo build --release first, or set GEARSWEEP_BIN")
    return path


@pytest.fixture(scope="session")
def cli(binary):
    """Runs the release binary and returns its parsed --json output."""

    def run(*args):
        out = subprocess.run([binary, *args, "--json"], capture_output=True, text=True)
        assert out.returncode == 0, out.stderr
        return json.loads(out.stdout)

    return run


SMALL_STUDY = """
[study]
name = "python-small"
description = "shaft 1 stiffness x kv/km, the seed otherwise"

[base]
preset = "seed"

[[axis]]
key = "shaft1.stiffness"
values = [6000.0, 8200.0, 11000.0]

[[axis]]
key = "mesh.kv_ratio"
values = [0.1, 0.2]

[sampling]
method = "grid"

[simulation]
t_end = 20.0

[output]
dir = "{out}"
chunk_size = {chunk}
"""


@pytest.fixture
def small_study(tmp_path):
    """Writes the six-variant study; returns (path, its default dataset folder)."""

    def write(chunk=100, name="small.toml"):
        out = tmp_path / "results"
        path = tmp_path / name
        path.write_text(SMALL_STUDY.format(out=out, chunk=chunk))
        return path, out

    return write


@pytest.fixture
def optimize_study(tmp_path):
    """studies/optimize-stiffness.toml loaded and run into a temporary folder: (its path,
    the Study, the dataset folder)."""
    import gearsweep as gs

    path = ROOT / "studies" / "optimize-stiffness.toml"
    study = gs.Study.load(path)
    return path, study, study.run(out=tmp_path / "data", progress=False)


def optimum_of(binary, path, data, out, *flags):
    """optimum.json of `gearsweep optimize` on the study at `path` from `data` into `out`."""
    done = subprocess.run(
        [binary, "optimize", str(path), "--data", str(data), "--out", str(out), "--quiet", *flags],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stderr
    return json.loads((out / "optimum.json").read_text())
