"""Risky zones: circular zones with a risk profile, polygon zones, and :class:`ZoneSet`.

A circular zone (the paper's model) has a source point ``center`` ``p``, a sensitivity distance
``radius`` ``r > 0`` and a weight ``w > 0``.  Its risk *density* at distance ``d = |x - p|`` is

==============  =======================  =====================================================
profile         density for ``d < r``    meaning
==============  =======================  =====================================================
``linear``      ``w (r - d)``            the paper's ``V(r, x) = r - x`` (default)
``uniform``     ``w``                    time (or distance) spent in the zone; chord length
``quadratic``   ``w (r² - d²) / r``      smooth at the centre, same peak ``w r`` as ``linear``
``gaussian``    ``w exp(-d²/(2σ²))``     a plume of width ``sigma`` (default ``r/3``), truncated
==============  =======================  =====================================================

and 0 for ``d >= r`` (the boundary itself carries no risk).  Each profile is an object of
:mod:`riskopt.profiles` (density, integrals, the planners' kernels) found in its registry.  A polygon zone has the ``uniform``
profile: density ``w`` in the open polygon.

:class:`ZoneSet` stores the zones as arrays (``centers (k, 2)``, ``radii (k,)``, ``weights (k,)``)
for vectorized queries, plus a shapely STRtree of the zones' bounding boxes to find quickly which
zones a piece of path can touch.

Every zone may also have an altitude band (``floor``/``ceiling``), be ``hard`` (a no-fly zone),
exist only in ``active`` windows, and carry the ``identifier``/``name``/``restriction`` an
authority published (:class:`ZoneAttrs`); circles may drift (``velocity``) and grow
(``growth``).  The package's rooms: ``_attrs`` (those attributes, :class:`Profile`,
:class:`Restriction`), ``circle``, ``polygon``, ``zoneset`` and ``from_dict``.
"""

from ._attrs import Profile, Restriction, ZoneAttrs, windows
from .circle import CircleZone
from .from_dict import zone_from_dict
from .polygon import PolygonZone
from .zoneset import Zone, ZoneSet, as_zoneset

__all__ = ["Profile", "Restriction", "ZoneAttrs", "CircleZone", "PolygonZone", "Zone",
           "ZoneSet", "as_zoneset", "zone_from_dict", "windows"]
