"""Risk profiles: the protocol and registry, closed forms against quadrature, the branch and
bound's derivative enclosures against finite differences, the NLP's smoothed densities."""

from __future__ import annotations

import math
import warnings
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import IntegrationWarning, quad

from riskopt import profiles
from riskopt.errors import RiskoptTypeError, UnknownNameError, ValidationError
from riskopt.profiles.gaussian import resolve_sigma
from riskopt.zones import Profile

ALL = [profiles.get(n) for n in profiles.names()]
IDS = [p.name for p in ALL]


def _params(prof, sigma):
    return {"sigma": sigma} if "sigma" in prof.params else {}


def _quad(f, a, b, points=()):
    pts = sorted(p for p in points if a < p < b)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", IntegrationWarning)
        return quad(f, a, b, epsabs=1e-15, epsrel=1e-13, limit=500, points=pts or None)[0]


def _line_oracle(prof, r, h, s0, s1, sigma):
    """∫ density(sqrt(h² + s²)) ds over [s0, s1], quad split at the chord's ends and the foot."""
    a = math.sqrt(max(float(Fraction(r) ** 2 - Fraction(h) ** 2), 0.0))   # correctly rounded
    lo, hi = max(s0, -a), min(s1, a)
    if hi <= lo:
        return 0.0
    kw = _params(prof, sigma)
    return _quad(lambda s: float(prof.density(math.hypot(h, s), r, 1.0, **kw)), lo, hi,
                 (0.0, -h, h))


# ----------------------------------------------------------------------------- registry


def test_registry_round_trip():
    assert profiles.names() == ("linear", "uniform", "quadratic", "gaussian")
    for p in ALL:
        assert isinstance(p, profiles.RiskProfile)
        assert profiles.get(p.name) is p
        assert profiles.get(p.name.upper()) is p
        assert profiles.get(p) is p
        assert profiles.get(Profile(p.name)) is p          # the zones' enum, every member
    assert {m.value for m in Profile} == set(profiles.names())
    assert [p.is_step for p in ALL] == [False, True, False, True]
    assert profiles.GAUSSIAN.params == ("sigma",)
    with pytest.raises(UnknownNameError, match="profile must be one of 'linear', 'uniform', "
                       "'quadratic', 'gaussian', got 'cubic'"):
        profiles.get("cubic")


def test_register_a_new_profile_and_refusals():
    class Half(type(profiles.LINEAR)):
        pass

    half = Half(name="half-linear")
    try:
        assert profiles.register(half) is half
        assert profiles.get("half-linear") is half and "half-linear" in profiles.names()
        with pytest.raises(ValidationError, match="already registered"):
            profiles.register(Half(name="half-linear"))
        profiles.register(half, replace=True)
    finally:
        profiles._REGISTRY.pop("half-linear", None)
    with pytest.raises(RiskoptTypeError, match="must implement"):
        profiles.register(object())


# ----------------------------------------------------------------------------- densities


@pytest.mark.parametrize("prof", ALL, ids=IDS)
def test_density_broadcasts_and_vanishes_outside(prof):
    d = np.linspace(0.0, 3.0, 7)[:, None]
    r = np.array([1.0, 2.0, 2.5])
    out = prof.density(d, r, 2.0)
    assert out.shape == (7, 3)
    assert np.all(out >= 0) and np.all(out[d[:, 0] >= 2.5] == 0)
    assert np.all(np.diff(out, axis=0) <= 0)                  # nonincreasing in d
    assert isinstance(prof.density(0.5, 1.0), float)
    np.testing.assert_allclose(prof.integrand(r, 0.3, 0.4), prof.density(0.5, r), rtol=1e-15)


@pytest.mark.parametrize("prof", ALL, ids=IDS)
def test_density_continuity_or_step_at_the_boundary(prof):
    r, w = 2.0, 1.5
    below = float(prof.density(r * (1 - 1e-12), r, w))
    assert float(prof.density(r, r, w)) == 0.0
    if prof.is_step:
        assert below > 1e-3 * w                               # a jump at r
    else:
        assert below < 1e-10                                  # continuous at r


def test_gaussian_density_and_sigma():
    g = profiles.GAUSSIAN
    assert float(g.density(0.0, 3.0, 2.0)) == 2.0
    assert float(g.density(1.0, 3.0)) == pytest.approx(math.exp(-4.5 / 9))   # sigma = r / 3
    assert float(g.density(1.0, 3.0, sigma=2.0)) == pytest.approx(math.exp(-1 / 8))
    step = float(g.density(3.0 - 1e-12, 3.0))
    assert step == pytest.approx(math.exp(-4.5), rel=1e-9)                   # e^{-r²/2σ²}
    np.testing.assert_array_equal(resolve_sigma([np.nan, 2.0], [3.0, 3.0]), [1.0, 2.0])
    with pytest.raises(ValidationError, match="sigma must be > 0 and finite, got -1.0"):
        g.density(1.0, 3.0, sigma=-1.0)


# ----------------------------------------------------------------------------- line integrals


@pytest.mark.parametrize("prof", ALL, ids=IDS)
def test_line_integral_matches_quadrature_on_random_pieces(prof):
    rng = np.random.default_rng(3)
    for _ in range(150):
        r = 10 ** rng.uniform(-1, 1.5)
        h = r * rng.choice([0.0, rng.uniform(0, 1), 1 - 10 ** rng.uniform(-9, -2), 1.2])
        a = math.sqrt(max(r * r - h * h, 0.0))
        s0, s1 = np.sort(rng.uniform(-1.3 * a - 0.1, 1.3 * a + 0.1, 2))
        sigma = r * rng.uniform(0.05, 2.0)
        val = float(prof.line_integral(r, h, s0, s1, **_params(prof, sigma)))
        ora = _line_oracle(prof, r, h, s0, s1, sigma)
        assert val == pytest.approx(ora, rel=1e-10, abs=1e-13 * r * r), (r, h, s0, s1, sigma)


@settings(max_examples=300, deadline=None)
@given(r=st.floats(0.05, 50.0), t=st.floats(0.0, 1.1), u0=st.floats(-1.5, 1.5),
       u1=st.floats(-1.5, 1.5), q=st.floats(0.02, 3.0))
def test_gaussian_line_integral_hypothesis(r, t, u0, u1, q):
    h, sigma = t * r, q * r
    s0, s1 = sorted((u0 * r, u1 * r))
    val = float(profiles.GAUSSIAN.line_integral(r, h, s0, s1, 2.0, sigma=sigma))
    ora = 2.0 * _line_oracle(profiles.GAUSSIAN, r, h, s0, s1, sigma)
    assert val == pytest.approx(ora, rel=1e-10, abs=1e-14 * r)
    assert val >= 0


def test_gaussian_line_integral_erf_form_and_broadcasting():
    from scipy.special import erf

    r, h, sigma = 4.0, 0.7, 1.3
    a = math.sqrt(r * r - h * h)
    lo, hi = -1.0, a                                          # the piece is clipped at a
    exact = (math.exp(-h * h / (2 * sigma ** 2)) * sigma * math.sqrt(math.pi / 2)
             * (erf(hi / (sigma * math.sqrt(2))) - erf(lo / (sigma * math.sqrt(2)))))
    assert float(profiles.GAUSSIAN.line_integral(r, h, lo, 10.0, sigma=sigma)) == \
        pytest.approx(exact, rel=1e-14)
    out = profiles.GAUSSIAN.line_integral([[1.0], [2.0]], [0.0, 0.5, 3.0], sigma=[0.5, 1.0, 1.0])
    assert out.shape == (2, 3) and out[0, 2] == 0.0 and out[1, 2] == 0.0
    with pytest.raises(ValidationError, match="r must be > 0"):
        profiles.GAUSSIAN.line_integral(-1.0, 0.0)


@pytest.mark.parametrize("prof", ALL, ids=IDS)
def test_weight_multiplies_and_full_chord_default(prof):
    kw = _params(prof, 0.8)
    full = float(prof.line_integral(2.0, 0.5, **kw))
    assert float(prof.line_integral(2.0, 0.5, -np.inf, np.inf, **kw)) == full
    assert float(prof.line_integral(2.0, 0.5, w=3.0, **kw)) == pytest.approx(3 * full, rel=1e-15)
    assert float(prof.line_integral(2.0, 2.0, **kw)) == 0.0


# ----------------------------------------------------------------------------- arcs


@pytest.mark.parametrize("prof", ALL, ids=IDS)
def test_arc_integral_matches_quadrature(prof):
    rng = np.random.default_rng(5)
    for _ in range(40):
        r = rng.uniform(0.5, 3.0)
        D = rng.choice([0.0, rng.uniform(0, 4)])
        R = rng.uniform(0.2, 4.0)
        psi0 = rng.uniform(-7, 7)
        psi1 = psi0 + rng.uniform(-7, 7)
        sigma = r * rng.uniform(0.1, 1.0)
        kw = _params(prof, sigma)

        def f(psi, D=D, R=R, r=r, kw=kw):
            d = math.sqrt((D - R) ** 2 + 4 * D * R * math.sin(psi / 2) ** 2)
            return float(prof.density(d, r, 1.0, **kw)) * R

        lo, hi = sorted((psi0, psi1))
        cuts = [lo, hi]
        if D > 0:
            kap = (D * D + R * R - r * r) / (2 * D * R)
            if -1 <= kap < 1:
                half = math.acos(kap)
                cuts += [2 * math.pi * k + sgn * half for k in range(-3, 4) for sgn in (-1, 1)]
        cuts += [2 * math.pi * k for k in range(-3, 4)]
        cuts = sorted(c for c in cuts if lo <= c <= hi)
        ora = sum(_quad(f, a, b) for a, b in zip(cuts[:-1], cuts[1:]))
        val = prof.arc_integral(r, D, R, psi0, psi1, 1.5, **kw)
        assert val == pytest.approx(1.5 * ora, rel=1e-10, abs=1e-13)


# ----------------------------------------------------------------------------- branch and bound


def _piece(prof, r, h, s0, s1, sigma):
    return np.asarray(prof.line_integral(r, h, s0, s1, **_params(prof, sigma)), dtype=float)


@pytest.mark.parametrize("prof", ALL, ids=IDS)
def test_dh_enclosure_contains_finite_differences(prof):
    rng = np.random.default_rng(17)
    eps = 1e-7
    n_checked = 0
    for _ in range(300):
        r = rng.uniform(0.5, 3.0)
        sigma = r * rng.uniform(0.1, 1.5)
        hl = rng.uniform(0, 1.1 * r)
        hu = hl + rng.uniform(0.01, 0.5) * r
        s0l = rng.uniform(-1.5 * r, 1.0 * r)
        s0u = s0l + rng.uniform(0, 0.5) * r
        s1l = s0u + rng.uniform(-0.3, 1.0) * r
        s1u = s1l + rng.uniform(0, 0.5) * r
        lo, hi = prof.dh_enclosure(np.array([r]), np.array([hl]), np.array([hu]),
                                   np.array([s0l]), np.array([s0u]), np.array([s1l]),
                                   np.array([s1u]), **_params(prof, np.array([sigma])))
        assert hi[0] <= 0 and lo[0] <= hi[0]
        m = 64
        h = rng.uniform(hl + eps, hu - eps, m)
        s0 = rng.uniform(s0l, s0u, m)
        s1 = np.maximum(rng.uniform(s1l, s1u, m), s0)
        fd = (_piece(prof, r, h + eps, s0, s1, sigma)
              - _piece(prof, r, h - eps, s0, s1, sigma)) / (2 * eps)
        tol = 1e-6 * (1 + np.abs(fd))
        assert np.all(fd >= lo[0] - tol), (r, hl, hu, s0l, s0u, s1l, s1u, sigma)
        assert np.all(fd <= hi[0] + tol), (r, hl, hu, s0l, s0u, s1l, s1u, sigma)
        n_checked += m
    assert n_checked == 300 * 64


def test_gaussian_dh_enclosure_is_tight_on_a_thin_cell():
    r, sigma, h = 3.0, 1.0, 0.8
    lo, hi = profiles.GAUSSIAN.dh_enclosure(r, h, h + 1e-9, -0.5, -0.5, 0.7, 0.7, sigma=sigma)
    eps = 1e-6
    fd = float((profiles.GAUSSIAN.line_integral(r, h + eps, -0.5, 0.7, sigma=sigma)
                - profiles.GAUSSIAN.line_integral(r, h - eps, -0.5, 0.7, sigma=sigma)) / (2 * eps))
    assert lo == pytest.approx(fd, rel=1e-6) and hi == pytest.approx(fd, rel=1e-6)


@pytest.mark.parametrize("prof", ALL, ids=IDS)
def test_integrand_is_the_derivative_in_the_end(prof):
    r, h, s0, s1, sigma = 2.0, 0.4, -1.0, 0.9, 0.7
    eps = 1e-6
    fd = (_piece(prof, r, h, s0, s1 + eps, sigma) - _piece(prof, r, h, s0, s1 - eps, sigma)) / (
        2 * eps)
    assert float(prof.integrand(r, h, s1, **_params(prof, sigma))) == pytest.approx(fd, rel=1e-7)


# ----------------------------------------------------------------------------- NLP smoothing


def _ocp_reference(ca, code, d2, r, w, kappa):
    """The NLP's smoothed densities as riskopt.trajopt.ocp._density wrote them (per zone)."""
    delta = kappa * r
    d = ca.sqrt(d2 + delta ** 2)
    z = r - d
    if code == "uniform":
        return w * (0.5 * (1 + ca.tanh(z / (2 * delta))))
    val = ca.fmax(z, 0) + delta * ca.log1p(ca.exp(-ca.fabs(z) / delta))
    if code == "quadratic":
        val = val * (r + d) / r
    return w * val


@pytest.mark.parametrize("prof", ALL, ids=IDS)
def test_smoothed_density_converges_and_matches_the_nlp(prof):
    ca = pytest.importorskip("casadi")
    x = ca.SX.sym("x")
    r, w = ca.DM([1.0, 2.0, 3.0]), ca.DM([1.0, 0.5, 2.0])
    expr = prof.smoothed_density(ca, x ** 2 * ca.DM.ones(3), r, w, 0.1, **_params(prof, 0.9))
    f = ca.Function("f", [x], [expr])
    g = None
    if prof.name != "gaussian":
        g = ca.Function("g", [x], [_ocp_reference(ca, prof.name, x ** 2 * ca.DM.ones(3), r, w,
                                                  0.1)])
    for xv in (0.0, 0.5, 1.4, 2.5, 3.5):
        if g is not None:                                     # same numbers as the NLP's
            np.testing.assert_array_equal(np.asarray(f(xv)), np.asarray(g(xv)))
    # kappa -> 0: the exact density (away from the boundary)
    for xv in (0.3, 0.7, 1.6, 2.6, 3.4):
        kw = _params(prof, 0.9)
        e = prof.smoothed_density(ca, ca.DM(xv * xv), r, w, 1e-5, **kw)
        exact = prof.density(xv, np.array([1.0, 2.0, 3.0]), np.array([1.0, 0.5, 2.0]), **kw)
        np.testing.assert_allclose(np.asarray(ca.evalf(e)).ravel(), exact, rtol=1e-4, atol=1e-4)
