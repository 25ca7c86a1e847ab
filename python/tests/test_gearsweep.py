"""gearsweep's Python package against its command line: the same answers for the same
input, studies run and read back through the library's dataset, errors as exceptions, and
an interrupted run resumed without loss."""

import _thread
import threading
import time

from conftest import optimum_of

import numpy as np
import pytest

import gearsweep as gs


def test_the_seed_natural_frequencies_and_mesh_lines_are_the_command_lines(cli):
    expected = cli("simulate", "--set", "shaft1.stiffness=9000", "--set", "mesh.kv_ratio=0.15")
    sim = gs.simulate(set={"shaft1.stiffness": 9000, "mesh.kv_ratio": 0.15})
    assert isinstance(sim.natural_hz, np.ndarray)
    np.testing.assert_allclose(sim.natural_hz, expected["natural_frequencies_hz"], rtol=1e-12)
    # The seed's lowest mode is near 286 Hz: a different gearbox or a unit slip fails this.
    assert 250 < sim.natural_hz[0] < 300
    lines = {c["name"]: c for c in expected["characteristic_frequencies"]}
    mine = {c["name"]: c for c in sim.to_dict()["characteristic_frequencies"]}
    for name in ["f_m1", "f_m2", "2f_m1", "2f_m2"]:
        assert mine[name]["freq_hz"] == pytest.approx(lines[name]["freq_hz"], rel=1e-12)
        assert mine[name]["amplitude"] == pytest.approx(lines[name]["amplitude"], rel=1e-9)
        assert mine[name]["present"] == lines[name]["present"]
    # The spectrum's arrays are the window's: the f_m2 line is the largest bin near 262 Hz.
    f, a = sim.spectrum["freq_hz"], sim.spectrum["amplitude"]
    near = (f > 250) & (f < 275)
    assert f[near][np.argmax(a[near])] == pytest.approx(lines["f_m2"]["freq_hz"], abs=2 * (f[1] - f[0]))
    assert sim.stable and sim.status == "ok"


def test_intervals_and_modes_are_the_command_lines_json(cli):
    expected = cli("intervals", "--vary", "shaft1.stiffness", "--speed-range", "780:860")
    found = gs.intervals(["shaft1.stiffness"], speed_range=(780, 860))
    assert found == expected
    modes = gs.modes(stability_points=0)
    assert modes == cli("modes", "--stability-points", "0")


def test_the_speed_response_is_the_command_lines_json_to_the_type(cli):
    expected = cli("response", "--speed-range", "790:850", "--points", "8", "--search-points", "0")
    found = gs.response(speed_range=(790, 850), points=8, search_points=0)
    # Lists where the JSON has lists (pairs were tuples), None where it has null.
    assert found == expected
    assert isinstance(found["range"], (dict, list)) and type(found["branches"]) is list


def test_bad_input_raises_bad_input_naming_the_key():
    with pytest.raises(gs.BadInput, match=r'ranges\["shaft3.stiffness"\]: the key is not among the varied keys'):
        gs.intervals(["shaft1.stiffness"], ranges={"shaft3.stiffness": (1e3, 9e4)})
    with pytest.raises(gs.BadInput, match=r'set\["shaft1.stifness"\].*did you mean .shaft1.stiffness.'):
        gs.simulate(set={"shaft1.stifness": 9000})
    with pytest.raises(gs.BadInput, match=r'set\["mesh.kv_ratio"\]: it has no effect here'):
        gs.simulate(set={"mesh.kv_ratio": 0.1}, mesh_shape="contact_length")
    with pytest.raises(gs.BadInput, match=r"mesh_shap="):
        gs.simulate(mesh_shap="sinusoid")
    with pytest.raises(gs.BadInput, match=r"speed_range="):
        gs.modes(speed_range=(900, 800))
    # BadInput is a GearsweepError: one except clause catches every gearsweep failure.
    assert issubclass(gs.BadInput, gs.GearsweepError)


def test_a_small_study_runs_and_reads_back_as_a_table(small_study, tmp_path):
    path, out = small_study()
    study = gs.Study.load(path)
    assert study.variants == 6
    assert any("6 variants" in line for line in study.check())
    with pytest.raises(gs.BadInput, match="run the study first"):
        study.dataset()
    folder = study.run(threads=2, progress=False)
    table = study.dataset()
    assert table.num_rows == 6
    assert set(table.column("status").to_pylist()) == {"ok"}
    stiff = sorted(set(table.column("shaft1.stiffness").to_pylist()))
    assert stiff == [6000.0, 8200.0, 11000.0]
    # A second run into the same folder is refused, and the dataset is left as it was.
    with pytest.raises(gs.BadInput):
        study.run(out=folder, progress=False)
    assert study.dataset(folder).num_rows == 6


def interrupted_after(seconds, call):
    """Runs call() with a Ctrl-C `seconds` in; returns how long it took to raise."""
    timer = threading.Timer(seconds, _thread.interrupt_main)  # what Ctrl-C does
    started = time.monotonic()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            call()
    finally:
        timer.cancel()
    return time.monotonic() - started


@pytest.mark.parametrize(
    "call",
    [
        # Each takes 3-10 s uninterrupted on a 2-CPU machine.
        lambda: gs.simulate(set={"mesh.backlash": 50e-6}, t_end=300),
        lambda: gs.response(set={"mesh.backlash": 50e-6}, speed_range=(700, 950)),
    ],
    ids=["simulate", "response"],
)
def test_ctrl_c_stops_a_single_long_call_within_moments(call):
    took = interrupted_after(0.3, call)
    assert took < 1.5, f"{took:.2f} s to stop"
    # The request ended with its call: the next one runs to its end.
    assert gs.simulate(t_end=1.0).status == "ok"


def test_ctrl_c_stops_a_study_run_and_a_resume_loses_nothing(small_study):
    path, out = small_study(chunk=1)
    study = gs.Study.load(path)
    seen = []

    def interrupt_after_two(done, total):
        seen.append(done)
        if done == 2:
            _thread.interrupt_main()  # what Ctrl-C does
            time.sleep(0.2)  # the run goes on meanwhile, as after a real Ctrl-C

    with pytest.raises(KeyboardInterrupt):
        study.run(threads=1, progress=interrupt_after_two)
    partial = study.dataset(complete=False)
    assert 2 <= partial.num_rows < 6, seen
    with pytest.raises(gs.BadInput):
        study.dataset()  # incomplete: refused where a missing row would bias an answer
    study.run(threads=1, resume=True, progress=False)
    table = study.dataset()
    ids = table.column("variant_index").to_pylist()
    assert sorted(ids) == list(range(6))
    # The variants run before the interrupt are kept as they were.
    before = dict(zip(partial.column("variant_index").to_pylist(), partial.column("dynamic_factor_max").to_pylist()))
    after = dict(zip(ids, table.column("dynamic_factor_max").to_pylist()))
    assert all(after[i] == v for i, v in before.items())


def test_keys_describe_every_parameter():
    keys = {k["name"]: k for k in gs.keys()}
    k = keys["shaft1.stiffness"]
    assert k["unit"] == "N m/rad" or "rad" in k["unit"]
    assert k["seed"] == 8200.0
    lo, hi = k["range"]
    assert lo < 8200.0 < hi


def test_optimize_gives_the_command_lines_answer(binary, optimize_study, tmp_path):
    path, study, data = optimize_study
    # The quadratic path, fast; the Kriging default is the ask-and-tell test's below.
    mine = study.optimize(data=data, surrogate="quadratic", out=tmp_path / "python")
    theirs = optimum_of(binary, path, data, tmp_path / "cli", "--surrogate", "quadratic")
    mine.pop("wall_s"), theirs.pop("wall_s")
    assert mine == theirs
    assert mine["recommended"]["design"]["shaft1.stiffness"] > 0
    assert (tmp_path / "python" / "optimum.json").exists()


def test_vary_takes_a_list_or_the_command_lines_comma_list():
    a = gs.intervals(["shaft1.stiffness", "shaft3.stiffness"], speed_range=(780, 860))
    b = gs.intervals("shaft1.stiffness,shaft3.stiffness", speed_range=(780, 860))
    assert a == b
    assert len(a["intervals"]) == 2
    with pytest.raises(gs.BadInput, match="vary="):
        gs.intervals(["shaft1.stifness"])


def test_ask_and_tell_reach_the_command_lines_kriging_answer(binary, optimize_study, tmp_path):
    path, study, data = optimize_study
    opt = gs.Optimizer(study, data=data)
    rounds = 0
    while designs := opt.ask():
        assert set(designs[0]) == set(opt.keys)
        if rounds == 1:
            # A state saved between ask and tell asks the same round again.
            opt = gs.Optimizer.from_state(study, opt.state())
            assert opt.ask() == designs
        with pytest.raises(gs.BadInput, match="designs were asked"):
            opt.tell(designs[:-1], [1.0] * (len(designs) - 1))
        opt.tell(designs, opt.evaluate(designs))
        rounds += 1
    mine = opt.outcome()
    assert mine["stop"] is not None and rounds >= 2
    theirs = optimum_of(binary, path, data, tmp_path / "cli", "--surrogate", "kriging")
    assert mine["evaluations"] == theirs["evaluations"]
    for key, value in theirs["recommended"]["design"].items():
        assert mine["best"]["design"][key] == pytest.approx(value, rel=1e-12), key


def test_an_optimization_stopped_by_ctrl_c_resumes_to_the_uninterrupted_answer(binary, optimize_study, tmp_path):
    path, study, data = optimize_study
    out = tmp_path / "python"
    # The Kriging loop takes about 20 s here; stopped a few rounds in.
    interrupted_after(3.0, lambda: study.optimize(data=data, surrogate="kriging", out=out))
    assert (out / "state.json").exists() and not (out / "optimum.json").exists()
    with pytest.raises(gs.BadInput, match="did not finish"):
        study.optimize(data=data, surrogate="kriging", out=out)  # would discard the state
    mine = study.optimize(data=data, surrogate="kriging", out=out, resume=True)
    theirs = optimum_of(binary, path, data, tmp_path / "cli", "--surrogate", "kriging")
    assert mine["evaluations"] == theirs["evaluations"]
    for key, value in theirs["recommended"]["design"].items():
        assert mine["recommended"]["design"][key] == pytest.approx(value, rel=1e-12), key


def _study_copy(tmp_path, name, replace=(), output=None):
    """studies/optimize-stiffness.toml copied into tmp_path with `replace` pairs applied and
    its [output] dir set to `output` (default tmp_path / "never-run")."""
    from conftest import ROOT

    text = (ROOT / "studies" / "optimize-stiffness.toml").read_text()
    for old, new in replace:
        assert old in text, old
        text = text.replace(old, new)
    text += f'\n[output]\ndir = "{output or tmp_path / "never-run"}"\n'
    path = tmp_path / name
    path.write_text(text)
    return gs.Study.load(path)


def test_an_optimizer_starts_from_nothing_with_the_studys_own_variants(optimize_study, tmp_path):
    _, _, data = optimize_study
    study = _study_copy(tmp_path, "fresh.toml")
    fresh = gs.Optimizer(study)
    first = fresh.ask()
    # Round 0 is the study's own sampling, every variant of it, asked again until told.
    assert len(first) == study.variants == 300
    assert fresh.ask() == first
    # Told the values the study's run wrote (None where a run is unstable), the loop is the
    # one started from that dataset: the same proposals, to the bit.
    table = study.dataset(dir=data)
    keys = fresh.keys
    assert [{k: table.column(k)[i].as_py() for k in keys} for i in range(300)] == first
    usable = [s == "ok" and st is not False for s, st in zip(table.column("status").to_pylist(), table.column("stable").to_pylist())]
    values = [v if u else None for v, u in zip(table.column("dynamic_factor_max").to_pylist(), usable)]
    assert values.count(None) > 0
    fresh.tell(first, values)
    from_data = gs.Optimizer(study, data=data)
    assert fresh.ask() == from_data.ask()
    # Any n a round once the last one is told; not while one is asked and untold.
    designs = fresh.ask()
    with pytest.raises(gs.BadInput, match="not yet told"):
        fresh.ask(2)
    fresh.tell(designs, fresh.evaluate(designs))
    assert len(fresh.ask(2)) == 2 and fresh.batch == 2


def test_told_values_the_metric_cannot_take_are_refused_not_filed_as_failures(optimize_study):
    _, study, data = optimize_study
    opt = gs.Optimizer(study, data=data)
    designs = opt.ask()
    for bad in [float("nan"), float("inf"), 0.0, -1.0]:
        values = [1.2] * len(designs)
        values[1] = bad
        with pytest.raises(gs.BadInput, match="design 1 .* tell None for a run that failed"):
            opt.tell(designs, values)
    # None is a failed run, and the round is then told.
    opt.tell(designs, [None] + [1.2] * (len(designs) - 1))


def test_a_restored_state_with_a_design_outside_the_box_is_refused(optimize_study):
    import json

    _, study, data = optimize_study
    opt = gs.Optimizer(study, data=data)
    state = json.loads(opt.state())
    state["state"]["known"][0]["sample"]["u"][0] = -7.5
    with pytest.raises(gs.BadInput, match="outside the study's box"):
        gs.Optimizer.from_state(study, json.dumps(state))


def test_no_feasible_design_is_a_gearsweep_error_with_the_answer_written(tmp_path):
    data = tmp_path / "data"
    study = _study_copy(
        tmp_path,
        "infeasible.toml",
        replace=[("samples = 300", "samples = 30"), ("resonance_margin = 0.05", "resonance_margin = 0.6")],
        output=data,
    )
    study.run(progress=False)
    for surrogate in ["quadratic", "kriging"]:
        out = tmp_path / surrogate
        with pytest.raises(gs.GearsweepError, match="no feasible design") as raised:
            study.optimize(surrogate=surrogate, out=out)
        # Not the request's fault: the computation found no answer (the CLI's exit 3).
        assert not isinstance(raised.value, gs.BadInput)
        assert (out / "optimum.json").exists()


def test_messages_name_pythons_options_not_the_command_lines(small_study):
    path, _ = small_study()
    study = gs.Study.load(path)
    study.run(progress=False)
    with pytest.raises(gs.BadInput) as raised:
        study.run(progress=False)
    message = str(raised.value)
    assert "resume=True" in message and "--" not in message, message


def test_the_dataset_is_handed_over_with_the_files_schema(small_study):
    import glob

    import pyarrow as pa
    import pyarrow.parquet as pq

    path, out = small_study(chunk=2)
    study = gs.Study.load(path)
    study.run(progress=False)
    mine = study.dataset()
    files = pq.read_table(sorted(glob.glob(str(out / "variants" / "*.parquet")))).sort_by("variant_index")
    assert mine.schema.remove_metadata() == files.schema.remove_metadata()
    def same(a, b):  # NaN is NaN here
        return a == b or (isinstance(a, float) and isinstance(b, float) and a != a and b != b)

    for name in files.column_names:
        a, b = mine.column(name).to_pylist(), files.column(name).to_pylist()
        assert all(same(x, y) for x, y in zip(a, b)) and len(a) == len(b), name
    assert str(mine.schema.field("variant_index").type) == "uint64"
    # Any Arrow library takes the same table through the PyCapsule protocol.
    v = study.arrow()
    assert len(v) == 6 and pa.table(v).num_rows == 6


def test_arguments_of_the_wrong_kind_are_refused_by_name():
    with pytest.raises(gs.BadInput, match=r'set\["shaft1.stiffness"\]: True is a bool, not a number'):
        gs.simulate(set={"shaft1.stiffness": True})
    with pytest.raises(gs.BadInput, match=r"set\[\"shaft1.stiffness\"\]: '9000' is a string, not a number"):
        gs.simulate(set={"shaft1.stiffness": "9000"})
    with pytest.raises(TypeError, match="argument 't_end': True is a bool, not a number"):
        gs.simulate(t_end=True)
    with pytest.raises(TypeError, match="argument 'harmonics': -1 is negative"):
        gs.modes(harmonics=-1)
    with pytest.raises(gs.BadInput, match="t_ned=.*did you mean 't_end='"):
        gs.simulate(t_ned=2)
    with pytest.raises(gs.BadInput, match="vary=: give at least one key"):
        gs.intervals([])
    # A range is any pair of numbers: a tuple, a list or a numpy array.
    expected = gs.modes(speed_range=(780, 860), stability_points=0)
    assert gs.modes(speed_range=[780, 860], stability_points=0) == expected
    assert gs.modes(speed_range=np.array([780.0, 860.0]), stability_points=0) == expected
    with pytest.raises(TypeError, match="argument 'speed_range'.*not a pair of numbers"):
        gs.modes(speed_range=(780, 860, 900))


def test_a_progress_that_is_no_callable_is_refused(small_study):
    path, _ = small_study()
    with pytest.raises(gs.BadInput, match="progress=: 5 is neither True, False nor a callable"):
        gs.Study.load(path).run(progress=5)


def test_tell_refuses_a_design_with_a_key_it_was_not_asked(optimize_study):
    _, study, data = optimize_study
    opt = gs.Optimizer(study, data=data)
    designs = opt.ask()
    extra = [dict(d) for d in designs]
    extra[0]["shaft2.damping"] = 1.0
    with pytest.raises(gs.BadInput, match="design 0 has 5 keys, but a design of this loop has exactly 4"):
        opt.tell(extra, [1.2] * len(designs))
    moved = [dict(d) for d in designs]
    moved[1]["shaft1.stiffness"] += 1.0
    with pytest.raises(gs.BadInput, match=r"design 1 is not the one asked \(shaft1.stiffness = [0-9.]+, asked [0-9.]+\)"):
        opt.tell(moved, [1.2] * len(designs))


def test_a_restored_round_zero_is_checked_and_a_stopped_loop_reopens_under_a_larger_budget(tmp_path):
    import json

    study = _study_copy(tmp_path, "small.toml", replace=[("samples = 300", "samples = 30"), ("max_evaluations = 200", "max_evaluations = 6")])
    opt = gs.Optimizer(study)
    opt.ask()
    state = json.loads(opt.state())
    for initial, why in [([0, 1, 999], "variant 999"), ([0, 0, 1], "twice"), ([], "no variant")]:
        state["initial"] = initial
        with pytest.raises(gs.BadInput, match=why):
            gs.Optimizer.from_state(study, json.dumps(state))
    while designs := opt.ask():
        opt.tell(designs, opt.evaluate(designs))
    assert opt.outcome()["stop"] == "budget" and opt.outcome()["evaluations"] == 6
    larger = _study_copy(tmp_path, "larger.toml", replace=[("samples = 300", "samples = 30"), ("max_evaluations = 200", "max_evaluations = 10")])
    again = gs.Optimizer.from_state(larger, opt.state())
    designs = again.ask()
    assert len(designs) == 4


def test_study_and_optimizer_counts_refuse_bools_and_negatives_by_name(optimize_study):
    _, study, data = optimize_study
    with pytest.raises(TypeError, match="argument 'threads': True is a bool"):
        study.optimize(data=data, threads=True)
    with pytest.raises(TypeError, match="argument 'batch': -1 is negative"):
        gs.Optimizer(study, data=data, batch=-1)
    opt = gs.Optimizer(study, data=data)
    with pytest.raises(TypeError, match="argument 'n': True is a bool"):
        opt.ask(True)
    designs = opt.ask()
    with pytest.raises(TypeError, match="True is a bool"):
        opt.tell(designs, [True] + [1.2] * (len(designs) - 1))


def test_gearsweep_cpu_is_taken_as_the_command_line_takes_it():
    import os
    import subprocess
    import sys

    run = lambda value: subprocess.run(
        [sys.executable, "-c", "import gearsweep"], env={**os.environ, "GEARSWEEP_CPU": value}, capture_output=True, text=True
    )
    assert run("baseline").returncode == 0
    bad = run("garbage")
    assert bad.returncode != 0 and "GEARSWEEP_CPU=garbage" in bad.stderr, bad.stderr


def _without_wall_time(answer):
    """An answer with its wall-clock times zeroed (the one thing two runs differ in)."""
    if isinstance(answer, dict):
        return {k: (0.0 if k == "wall_s" else _without_wall_time(v)) for k, v in answer.items()}
    if isinstance(answer, list):
        return [_without_wall_time(v) for v in answer]
    return answer


EVERY_COMMAND = {
    "keys": (lambda: gs.keys(), ["keys"]),
    "simulate": (
        lambda: gs.simulate(t_end=2.0, set={"shaft1.stiffness": 9000}).to_dict(),
        ["simulate", "--t-end", "2", "--set", "shaft1.stiffness=9000"],
    ),
    "modes": (lambda: gs.modes(stability_points=3), ["modes", "--stability-points", "3"]),
    "intervals": (
        lambda: gs.intervals(["shaft2.stiffness"], speed_range=(700, 900)),
        ["intervals", "--vary", "shaft2.stiffness", "--speed-range", "700:900"],
    ),
    "response": (
        lambda: gs.response(speed_range=(790, 850), points=6, search_points=0, sweep_time=0),
        ["response", "--speed-range", "790:850", "--points", "6", "--search-points", "0", "--sweep-time", "0"],
    ),
}


@pytest.mark.parametrize("command", sorted(EVERY_COMMAND))
def test_every_command_gives_the_command_lines_json(cli, command):
    # One request through the library twice, by Python and by the binary: the same JSON,
    # value for value and type for type (issue 40). A rule kept by one frontend differs here.
    python_call, argv = EVERY_COMMAND[command]
    found, expected = _without_wall_time(python_call()), _without_wall_time(cli(*argv))
    assert found == expected
    assert found, "an empty answer compares equal to anything empty"


def test_check_prints_what_study_check_returns(binary, small_study):
    import subprocess

    path, _ = small_study()
    out = subprocess.run([binary, "check", str(path)], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert out.stdout.splitlines() == gs.Study.load(str(path)).check()


@pytest.mark.parametrize(
    "call, wrong, right",
    [
        (lambda: gs.modes(stabilty_points=2), "stabilty_points", "stability_points"),
        (lambda: gs.intervals(["shaft1.stiffness"], tolerence=1e-6), "tolerence", "tolerance"),
        (lambda: gs.response(serch_points=0), "serch_points", "search_points"),
        (lambda: gs.simulate(orbit=True), "orbit", "orbits"),
    ],
)
def test_a_misspelt_keyword_is_named_with_the_functions_own_spelling(call, wrong, right):
    # The suggestions come from each function's own signature, the one place its keywords
    # are written (they were a second list beside it).
    with pytest.raises(gs.BadInput, match=f"{wrong}=.*did you mean '{right}='"):
        call()
