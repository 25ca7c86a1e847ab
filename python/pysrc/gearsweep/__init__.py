"""gearsweep from Python: the torsional dynamics of two-stage gearboxes.

The functions and classes here are the gearsweep library's own commands, built from keyword
arguments named as the command line's flags, and return what the command line's ``--json``
prints (as dicts and lists) or numpy arrays where the data are arrays. Errors raise
:class:`GearsweepError` with the command line's message; a request at fault raises its
subclass :class:`BadInput`, naming the key or argument. See docs/python.md.
"""

from ._gearsweep import (
    BadInput,
    GearsweepError,
    Optimizer,
    Simulation,
    Study,
    Variants,
    __version__,
    intervals,
    keys,
    modes,
    response,
    simulate,
)

__all__ = [
    "BadInput",
    "GearsweepError",
    "Optimizer",
    "Simulation",
    "Study",
    "Variants",
    "__version__",
    "intervals",
    "keys",
    "modes",
    "response",
    "simulate",
]
