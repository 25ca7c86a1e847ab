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
