"""Receding-horizon replanning while the drone flies (issue 15).

:class:`Replanner` re-plans the next seconds of flight from the measured state and the zones
known now, warm started from its previous plan shifted in time, within a time budget, and never
returns None.  :func:`fly` closes the loop in simulation.  The modules: :mod:`.options`
(:class:`ReplanOptions`), :mod:`.result` (:class:`ReplanStatus`, :class:`ReplanStep`),
:mod:`.guidance` (the safest path and its reference), :mod:`.horizon` (the short-horizon NLP),
:mod:`.motion` (shifted plans, braking, windows), :mod:`.replanner` (:class:`Replanner`) and
:mod:`.closed_loop` (:func:`fly`, :class:`Flight`).
"""

from __future__ import annotations

from .closed_loop import Flight, fly
from .options import ReplanOptions, ReplanSolver
from .replanner import Replanner
from .result import ReplanStatus, ReplanStep

__all__ = ["Replanner", "ReplanOptions", "ReplanSolver", "ReplanStatus", "ReplanStep", "fly",
           "Flight"]
