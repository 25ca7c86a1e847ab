"""Type stubs of gearsweep's Python package (the compiled module gearsweep._gearsweep)."""

from os import PathLike
from typing import Any, Callable, Dict, List, Mapping, Optional, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

# Every long call (simulate, modes, intervals, response, Study.run, Study.optimize,
# Optimizer.evaluate) releases the GIL and raises KeyboardInterrupt within moments of a Ctrl-C,
# discarding what it had computed.

class GearsweepError(Exception):
    """A gearsweep computation failed; the message is the command line's."""

class BadInput(GearsweepError):
    """The request was at fault and nothing was computed or written; the message names the
    key or argument."""

def keys() -> List[Dict[str, Any]]:
    """Every parameter key: ``name``, ``unit``, ``seed`` (the seed preset's value, None when
    it has none), ``range`` (the valid (min, max), in the unit) and ``description``."""

def simulate(
    preset: str = "seed",
    set: Optional[Mapping[str, float]] = None,
    t_end: Optional[float] = None,
    method: str = "auto",
    signal: Optional[str] = None,
    orbits: bool = False,
    **models: str,
) -> "Simulation":
    """One run, as ``gearsweep simulate --json``.

    preset: the starting gearbox ("seed"). set: parameter key -> value, in the key's unit
    (see keys()). t_end: simulated time, s (default 100). method: "auto" (exact propagation
    where the gearbox is linear time-periodic, else RK45), "rk45", "dop853", "bdf",
    "transition". signal: the analysed and kept signal (default "speed.load", rad/s).
    orbits: search every periodic orbit of a gearbox with backlash. models: the model
    choices named as the command line's flags, e.g. mesh_shape="contact_length",
    driver="induction_motor", load="fan", mesh_phase="rotation", mesh_stiffness="iso6336".
    """

class Simulation:
    """One simulation's answer."""

    @property
    def metrics(self) -> Optional[Dict[str, Any]]:
        """The steady window's metrics (dynamic factors, signal RMS, extreme mesh forces in N),
        as in ``simulate --json``; None when the run ended early."""
    @property
    def natural_hz(self) -> npt.NDArray[np.float64]:
        """Natural frequencies of the engaged gearbox, Hz, lowest first."""
    @property
    def spectrum(self) -> Optional[Dict[str, npt.NDArray[np.float64]]]:
        """The steady window's amplitude spectrum: ``freq_hz`` (Hz) and ``amplitude`` (the
        signal's unit); None when the run ended before the window."""
    @property
    def peaks(self) -> List[Dict[str, Any]]:
        """The spectrum's peaks, largest first: freq_hz (Hz), amplitude, rel_amplitude, label."""
    @property
    def status(self) -> str:
        """"ok", or why the run ended early."""
    @property
    def stable(self) -> bool:
        """True when the run completed without diverging (status "ok")."""
    def time_series(
        self, signal: Optional[str] = None
    ) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """The kept series: times t (s) and values x (the signal's unit). A run keeps one
        signal: pass ``signal=`` to simulate() for another."""
    def to_dict(self) -> Dict[str, Any]:
        """The whole answer as ``simulate --json`` prints it."""

def modes(
    preset: str = "seed",
    set: Optional[Mapping[str, float]] = None,
    speed_range: Optional[Tuple[float, float]] = None,
    critical_energy: Optional[float] = None,
    harmonics: Optional[int] = None,
    stability_points: Optional[int] = None,
    **models: str,
) -> Dict[str, Any]:
    """Modes, Campbell crossings, the critical margin and a Floquet scan, as
    ``gearsweep modes --json``. speed_range: driver rpm (default the nominal speed -30 % to
    +30 %); critical_energy: mesh strain-energy share from which a mode counts (default 0.1);
    harmonics: mesh harmonics among the excitations (default 5); stability_points: speeds
    of the Floquet scan (default 121, 0: none)."""

def intervals(
    vary: Union[str, List[str]],
    preset: str = "seed",
    set: Optional[Mapping[str, float]] = None,
    speed_range: Optional[Tuple[float, float]] = None,
    harmonics: Optional[int] = None,
    margin: Optional[float] = None,
    critical_energy: Optional[float] = None,
    tolerance: Optional[float] = None,
    ranges: Optional[Mapping[str, Tuple[float, float]]] = None,
    map_points: Optional[int] = None,
    **models: str,
) -> Dict[str, Any]:
    """The exact safe intervals of each key in ``vary`` (a list, or "a,b" as ``--vary``), as
    ``gearsweep intervals --json``.
    margin: required relative margin between a natural frequency and an excitation (default
    0.05); ranges: key -> (min, max) searched (default base / 4 to base x 4); tolerance:
    relative tolerance of every interval end (default 1e-6); map_points: grid points per axis
    of the margin map when two keys vary (default 41)."""

def response(
    preset: str = "seed",
    set: Optional[Mapping[str, float]] = None,
    speed_range: Optional[Tuple[float, float]] = None,
    points: Optional[int] = None,
    sweep_time: Optional[float] = None,
    max_period: Optional[int] = None,
    search_points: Optional[int] = None,
    **models: str,
) -> Dict[str, Any]:
    """The speed response (every branch, bifurcations, run-up and run-down), as
    ``gearsweep response --json``. points: across the range (default 60); sweep_time: each
    sweep's duration, s (default 20, 0: none); max_period: longest branch period in mesh
    periods (default 4); search_points: attractor-search speeds (default 5)."""

class Study:
    """A study file, loaded and validated."""

    @staticmethod
    def load(path: Union[str, PathLike]) -> "Study":
        """Loads and validates the study file (BadInput naming the line when it is wrong)."""
    @property
    def variants(self) -> int:
        """The number of variants."""
    @property
    def name(self) -> str: ...
    @property
    def default_out(self) -> str:
        """The dataset folder a run writes by default ([output] dir)."""
    def check(self) -> List[str]:
        """The study described in words, as ``gearsweep check`` prints it."""
    def run(
        self,
        out: Optional[Union[str, PathLike]] = None,
        threads: Optional[int] = None,
        resume: bool = False,
        progress: Union[bool, Callable[[int, int], Any], None] = None,
    ) -> str:
        """Runs the study into ``out`` (default [output] dir) and returns the dataset folder.
        progress: True/None on stderr, False none, or ``callable(done, total)``. Ctrl-C
        raises KeyboardInterrupt within moments: every finished variant is kept, the ones
        cut short are not written, and ``resume=True`` runs the rest."""
    def dataset(
        self, dir: Optional[Union[str, PathLike]] = None, complete: bool = True
    ) -> Any:
        """The variants as a ``pyarrow.Table``, read through the library's verified
        ``Dataset::open``; ``complete=False`` reads an interrupted or running one. Handed
        over through the Arrow C stream without a copy, with the files' own schema."""
    def arrow(
        self, dir: Optional[Union[str, PathLike]] = None, complete: bool = True
    ) -> "Variants":
        """The variants as an Arrow table any Arrow library takes without a copy
        (``polars.DataFrame(v)``, ``pyarrow.table(v)``): the PyCapsule protocol."""
    def optimize(
        self,
        data: Optional[Union[str, PathLike]] = None,
        surrogate: Optional[str] = None,
        out: Optional[Union[str, PathLike]] = None,
        threads: Optional[int] = None,
        resume: bool = False,
    ) -> Dict[str, Any]:
        """The study's [optimize] run to its answer, as ``gearsweep optimize STUDY``: from
        its complete dataset ``data`` (default [output] dir), ``surrogate`` ("kriging" or
        "quadratic") in place of the study's, into ``out`` (default DATA/optimize).
        ``resume=True`` goes on from the state a Kriging loop saved after its last full
        round (after a Ctrl-C or a killed run), as ``--resume``. Returns optimum.json's
        content; no feasible design raises GearsweepError (the answer still written)."""

class Variants:
    """A study's dataset, read and checked, as an Arrow table (``__arrow_c_stream__``)."""

    def __arrow_c_stream__(self, requested_schema: Any = None) -> Any: ...
    def __len__(self) -> int: ...

class Optimizer:
    """A study's Kriging loop on the library's state machine, asked a round of designs at a
    time and told the values the caller computed."""

    def __init__(
        self,
        study: Study,
        data: Optional[Union[str, PathLike]] = None,
        batch: Optional[int] = None,
    ) -> None:
        """Starts the loop from the study's complete dataset ``data`` (default [output]
        dir), ``batch`` designs a round (default the study's [optimize] batch). With no
        ``data`` and no dataset in [output] dir, from nothing: the first ask() returns the
        study's own variants, all of them."""
    @staticmethod
    def from_state(study: Study, state: str) -> "Optimizer":
        """The loop saved by state(), for the same study (BadInput for another's)."""
    def state(self) -> str:
        """The loop's state as JSON (a round asked and not told is asked again)."""
    @property
    def batch(self) -> int: ...
    @property
    def keys(self) -> List[str]:
        """The keys of every design, in order."""
    def ask(self, n: Optional[int] = None) -> List[Dict[str, float]]:
        """The next round's designs (key -> value, the key's unit), the same until told; an
        empty list once the loop has stopped. ``n`` proposals (default the batch, which n
        then becomes); refused while a round of another size is asked and not told."""
    def tell(self, designs: List[Dict[str, float]], values: List[Optional[float]]) -> None:
        """The values of the designs asked, in their order (None for a failed run; NaN,
        infinities and, under the log transform, values <= 0 are refused)."""
    def evaluate(self, designs: List[Dict[str, float]]) -> List[Optional[float]]:
        """The study's own true model of the designs asked (what gearsweep optimize uses)."""
    def outcome(self) -> Dict[str, Any]:
        """The loop's result so far: rounds, ``best`` (with its ``design``), ``stop``
        (None while it goes on), ``evaluations``."""
