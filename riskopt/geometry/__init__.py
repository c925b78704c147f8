"""Exact planar geometry: straight and circular-arc pieces, paths, the rectangular terrain, and the
circle math the planners need (intersections, tangents, common tangents).

Arcs are arcs: a :class:`Path` made of :class:`Straight` and :class:`Arc` pieces has an exact length
and exact exposure.  Polylines appear only when a user asks for them (:meth:`Path.sample`), and the
default sampling of an arc is *circumscribed* (it stays on or outside the arc's circle), so a path
that goes around a zone along its boundary still has zero risk once sampled.

Conventions: points are ``ndarray`` of shape ``(2,)`` in metres; angles in radians, measured
counter-clockwise from the +x axis; an arc's ``sweep`` is positive counter-clockwise.

Tangency is not a crossing: a line at distance exactly ``r`` from a centre does not enter the disk.

The package, by concept: :mod:`~riskopt.geometry.pieces` (:class:`Straight`, :class:`Arc`),
:mod:`~riskopt.geometry.path` (:class:`Path` and its sampling), :mod:`~riskopt.geometry.avoid`
(zone-aware sampling, the zones duck-typed: geometry sits below :mod:`riskopt.zones`),
:mod:`~riskopt.geometry.terrain` (:class:`Rectangle`) and :mod:`~riskopt.geometry.circles`
(intersections and tangents).
"""

from __future__ import annotations

from .avoid import AvoidOptions, avoid_zones, sample_arc_avoiding  # noqa: F401
from .avoid import avoid_zones as _avoid_zones  # noqa: F401  (the former module's name)
from .circles import (  # noqa: F401  (TWO_PI, _unit: the former module's helpers)
    TWO_PI,
    _unit,
    circle_circle_intersections,
    common_tangents,
    line_circle_intersections,
    segment_circle_intersections,
    tangents_from_point,
)
from .path import Path
from .pieces import Arc, Piece, Straight
from .terrain import Rectangle

__all__ = [
    "Straight",
    "Arc",
    "Piece",
    "Path",
    "Rectangle",
    "line_circle_intersections",
    "segment_circle_intersections",
    "circle_circle_intersections",
    "tangents_from_point",
    "common_tangents",
]
