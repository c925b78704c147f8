"""Real airspace: the UAS geographical zones authorities publish, as riskopt zones.

:func:`load_zones` reads a zone file -- EUROCAE ED-269 (:mod:`~riskopt.airspace.ed269`),
ED-318 LayeredGeoJSON (:mod:`~riskopt.airspace.ed318`), OpenAIP airspace GeoJSON
(:mod:`~riskopt.airspace.openaip`), a QGroundControl ``.plan`` geoFence
(:mod:`~riskopt.airspace.qgc`), KML (:mod:`~riskopt.airspace.kml`, with fastkml) or plain
GeoJSON (:mod:`~riskopt.airspace.geojson`), guessed by :mod:`~riskopt.airspace.detect` -- into a
:class:`~riskopt.zones.ZoneSet` in the local East-North-Up frame at an origin (the exact
ellipsoidal tangent plane of :mod:`riskopt.geo`).  Circles stay exact circles, polygons stay
polygons; every zone keeps its identifier, name, restriction, hardness and band.

* Heights: local ``z`` is metres above the origin's ground, flat ground assumed (AGL limits as
  published, AMSL limits minus the ground elevation, flight levels on the standard atmosphere).
* Restrictions: :class:`~riskopt.airspace.policy.RestrictionPolicy` (PROHIBITED is hard; the
  others weights; overridable).
* Time: :mod:`~riskopt.airspace.schedule` evaluates the published applicability in UTC at
  ``at=`` (an instant or a window).
* What was read, kept and dropped (and why): :class:`~riskopt.airspace.report.ImportReport`,
  kept as ``ZoneSet.import_report``.

The package sits beside :mod:`riskopt.exposure` in the layers: it imports only zones, geo,
errors, _validation and _io.
"""

from ._common import ZoneFileError
from .detect import FORMATS, detect_format
from .load import GeoOrigin, load_zones
from .policy import DEFAULT_POLICY, RestrictionPolicy
from .report import DroppedZone, ImportedZone, ImportReport
from .schedule import Applicability, Period, Slot

__all__ = ["load_zones", "FORMATS", "detect_format", "RestrictionPolicy", "DEFAULT_POLICY",
           "ImportReport", "ImportedZone", "DroppedZone", "ZoneFileError", "GeoOrigin",
           "Applicability", "Period", "Slot"]
