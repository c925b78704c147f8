"""Flight reports: one self-contained, interactive HTML page per problem (plotly, loaded on use).

:func:`report` draws the terrain and zones (shaded by density) with every strategy's path,
the Pareto front (click a point: its trajectory on the map, its risk rate, cumulative risk,
speed, altitude, thrust and battery over time), the comparison table, the provenance, and
download links for the exports.  ``riskopt report``, ``--report`` on ``solve``, ``sweep`` and
``demo``, and ``riskopt demo`` / ``riskopt study`` write it.

* :mod:`~riskopt.report.content`: the entries (one per trajectory) and the plotly figures;
* :mod:`~riskopt.report.page`: the page itself, :func:`report` and :class:`ReportOptions`.
"""

from __future__ import annotations

from .content import Entry
from .page import ReportOptions, report

__all__ = ["report", "ReportOptions", "Entry"]
