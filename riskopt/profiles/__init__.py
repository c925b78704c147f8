r"""Risk profiles: the risk density of a circular zone as a function of the distance to its centre.

A circular zone has a centre ``p``, a radius ``r > 0`` and a weight ``w > 0``; its profile gives
the density ``rho(d)`` at distance ``d = |x - p|``, zero for ``d >= r``.  Every profile is one
object implementing :class:`RiskProfile`, registered by name:

==============  ===============================  ==========  =============================
name            density for ``d < r``            step at r   zone fields (``params``)
==============  ===============================  ==========  =============================
``linear``      ``w (r - d)`` (the paper's)      no          --
``uniform``     ``w``                            yes         --
``quadratic``   ``w (r² - d²) / r``              no          --
``gaussian``    ``w exp(-d² / (2 sigma²))``      yes         ``sigma`` (default ``r / 3``)
==============  ===============================  ==========  =============================

Every consumer of a density goes through the protocol: zones (``density``), exposure
(``line_integral``, ``arc_integral``), the rectilinear branch and bound (``integrand``,
``dh_enclosure``) and the NLP (``smoothed_density``, ``is_step``).  A new profile is one new
file defining an object with these members, registered with :func:`register`.

Line geometry
-------------
A straight line at distance ``h >= 0`` from the centre is parameterised by the arclength ``s``
from the foot of the perpendicular, so the point at ``s`` is at distance ``sqrt(h² + s²)``; the
line crosses the open disk on the chord ``|s| < a = sqrt(r² - h²)``.  A piece ``[s0, s1]`` of the
line (``None`` for an unbounded end) is clipped to the chord.

Arc geometry
------------
An arc of radius ``R`` whose centre is at distance ``D`` from the zone's centre is parameterised
by ``psi``, the angle at the arc's centre between the point and the direction to the zone's
centre: the point is at distance ``d`` with ``d² = (D - R)² + 4 D R sin²(psi / 2)``, and the
arclength is ``ds = R dpsi``.

Examples
--------
>>> from riskopt import profiles
>>> profiles.names()
('linear', 'uniform', 'quadratic', 'gaussian')
>>> lin = profiles.get("linear")
>>> float(lin.density(1.0, 2.0, 3.0)), float(lin.line_integral(2.0, 0.0))
(3.0, 4.0)
>>> profiles.get(lin) is lin, profiles.get("uniform").is_step
(True, True)
>>> profiles.get("cubic")
Traceback (most recent call last):
...
riskopt.errors.UnknownNameError: profile must be one of 'linear', 'uniform', 'quadratic', 'gaussian', got 'cubic'
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

from ..errors import RiskoptTypeError, UnknownNameError, ValidationError
from .gaussian import GAUSSIAN, GaussianProfile
from .linear import LINEAR, LinearProfile
from .quadratic import QUADRATIC, QuadraticProfile
from .uniform import UNIFORM, UniformProfile

__all__ = ["RiskProfile", "get", "register", "names", "LINEAR", "UNIFORM", "QUADRATIC",
           "GAUSSIAN", "LinearProfile", "UniformProfile", "QuadraticProfile", "GaussianProfile"]


@runtime_checkable
class RiskProfile(Protocol):
    r"""What every risk profile implements.

    All array arguments broadcast against each other (numpy rules) and results have the
    broadcast shape (a float for scalar input), unless stated otherwise.  ``**params`` are the
    profile's zone fields, named in :attr:`params` (e.g. ``sigma=`` for ``gaussian``); each
    broadcasts like the other arrays and may be omitted (its default is used).  The weight ``w``
    multiplies every value; the kernels of the branch and bound are per unit weight.

    The density must be nonincreasing in ``d`` and zero for ``d >= r``: the branch and bound's
    bounds on :meth:`integrand` over a box of ``(h, s)`` take its values at the box's corners.

    Attributes
    ----------
    name : str
        Registry name, as in problem files (``profile: gaussian``).
    is_step : bool
        True when the density jumps at ``d = r`` (``uniform``, ``gaussian``): the NLP refines a
        step density's risk estimate by denser sampling rather than by sharper smoothing.
    params : tuple of str
        Zone fields the profile reads, passed as keyword arguments (``()`` for none).
    concave_on_chords : bool
        True when the density restricted to any straight line is concave on the line's chord of
        the disk (``linear``, ``uniform``, ``quadratic``; not ``gaussian``): the safest path's
        cross-section certificate then needs no sampling across the chord.  False is always safe
        (a looser bound).
    """

    name: str
    is_step: bool
    params: tuple[str, ...]
    concave_on_chords: bool

    def density(self, d: Any, r: Any, w: Any = 1.0, **params: Any) -> Any:
        """Density at distance ``d >= 0`` (zero for ``d >= r``).

        Parameters
        ----------
        d, r, w : array_like
            Distance to the centre (m), radius (m, > 0), weight.

        Returns
        -------
        ndarray or float
        """

    def smoothed_density(self, ca: Any, d2: Any, r: Any, w: Any, kappa: Any,
                         **params: Any) -> Any:
        """The smooth density the NLP integrates (a CasADi expression, elementwise).

        With ``delta = kappa r`` and ``d~ = sqrt(d2 + delta²)`` (smooth at the centre), a
        continuous profile's ``max(0, r - d)`` factor becomes ``softplus_delta(r - d~)`` and a step
        becomes the logistic ``(1 + tanh((r - d~) / (2 delta))) / 2``; each converges to
        :meth:`density` as ``kappa -> 0``.

        Parameters
        ----------
        ca : module
            ``casadi`` (passed in: profiles never import it).
        d2 : CasADi expression
            Squared distance ``|x - p|²`` to the centre (not its square root, so that ``d~`` is
            one ``sqrt``).
        r, w, kappa : float or CasADi DM/SX, broadcasting elementwise with ``d2``
            Pass ``w = 1.0`` for the unweighted density (CasADi drops the product by one).

        Returns
        -------
        CasADi expression, the shape of ``d2``
        """

    def line_integral(self, r: Any, h: Any, s0: Any = None, s1: Any = None, w: Any = 1.0,
                      **params: Any) -> Any:
        """``∫ rho(sqrt(h² + s²)) ds`` over ``[s0, s1]`` clipped to the chord (closed form).

        Parameters
        ----------
        r, h : array_like
            Radius (> 0, finite) and distance of the line from the centre (sign ignored).
        s0, s1 : array_like or None
            Ends of the piece along the line from the foot of the perpendicular (``None``:
            unbounded; a full crossing by default).
        w : array_like, default 1

        Returns
        -------
        ndarray or float, >= 0
            Zero where ``h >= r`` or the piece misses the chord.

        Raises
        ------
        ValidationError
            For a non-finite ``r`` or ``h``, ``r <= 0`` or a NaN end.
        """

    def arc_integral(self, r: float, D: float, R: float, psi0: float, psi1: float,
                     w: float = 1.0, **params: Any) -> float:
        """``∫ rho(d(psi)) R dpsi`` along an arc between ``psi0`` and ``psi1`` (either order).

        Scalars only.  The parts of the arc inside the disk are found exactly; each profile
        says whether the integral on them is a closed form or adaptive quadrature, and its error.
        """

    def integrand(self, r: Any, h: Any, s: Any, **params: Any) -> Any:
        """``rho(sqrt(h² + s²))`` per unit weight: the derivative of a piece's integral in its
        end ``s1`` (and minus that in ``s0``)."""

    def dh_enclosure(self, r: Any, hl: Any, hu: Any, s0l: Any, s0u: Any, s1l: Any, s1u: Any,
                     **params: Any) -> tuple[Any, Any]:
        """Enclosure ``(lo, hi)`` of ``d/dh`` of the piece integral (per unit weight) over a
        cell: ``0 <= hl <= h <= hu``, ``s0l <= s0 <= s0u``, ``s1l <= s1 <= s1u``.

        ``hi <= 0`` (the integral decreases as the line moves out); ``lo`` may be ``-inf`` where
        the integral is not usefully Lipschitz in ``h`` (a step density near a tangent line).
        """


_REGISTRY: dict[str, RiskProfile] = {}


def _key(name: str) -> str:
    return name.strip().lower()


def register(profile: RiskProfile, *, replace: bool = False) -> RiskProfile:
    """Add ``profile`` to the registry under ``profile.name`` and return it.

    Raises
    ------
    RiskoptTypeError
        When ``profile`` does not implement :class:`RiskProfile`.
    ValidationError
        When the name is taken (unless ``replace=True``).
    """
    if not isinstance(profile, RiskProfile) or not isinstance(getattr(profile, "name", None),
                                                               str):
        raise RiskoptTypeError(f"profile must implement riskopt.profiles.RiskProfile, "
                               f"got {profile!r}")
    key = _key(profile.name)
    if key in _REGISTRY and not replace and _REGISTRY[key] is not profile:
        raise ValidationError("profile", "is already registered (pass replace=True)",
                              profile.name)
    _REGISTRY[key] = profile
    return profile


def get(profile: Any) -> RiskProfile:
    """The registered profile named ``profile`` (a str, a :class:`riskopt.Profile` member, or
    a :class:`RiskProfile`, returned as is).

    Raises
    ------
    UnknownNameError
        Listing the registered names.
    """
    if isinstance(profile, RiskProfile) and not isinstance(profile, str):
        return profile
    name = getattr(profile, "value", profile)
    if isinstance(name, str) and _key(name) in _REGISTRY:
        return _REGISTRY[_key(name)]
    raise UnknownNameError("profile", name, names())


def names() -> tuple[str, ...]:
    """Names of the registered profiles, in registration order."""
    return tuple(p.name for p in _REGISTRY.values())


for _p in (LINEAR, UNIFORM, QUADRATIC, GAUSSIAN):
    register(_p)
del _p
