"""The tire force laws of :mod:`wmr_mj.plants.tire` as mathematics: curves, peaks, symmetry,
the friction circle under combined slip, the inverses and the relaxation step."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from wmr_mj.plants import tire
from wmr_mj.plants.mujoco import MujocoParams

C_K, C_A = 15.0, 10.0  # the plant's default stiffnesses per unit load
MF = {"C_x": 1.65, "E_x": 0.5, "C_y": 1.3, "E_y": -0.35}  # the plant's default shape
FZ = 24.5  # N, a wheel's static load on the paper's robot
MODELS = {
    "fiala": lambda k, a, fz, mu: tire.fiala(k, a, fz, mu, C_K, C_A),
    "magic_formula": lambda k, a, fz, mu: tire.magic_formula(k, a, fz, mu, C_K, C_A, **MF),
}


def magic(slip: float, stiffness: float, C: float, D: float, E: float, mu: float) -> float:
    """Pacejka's formula written out here, with B C D the slip stiffness and D = mu F_z."""
    B = stiffness * FZ / (C * D) if D else 0.0
    x = B * slip
    return D * math.sin(C * math.atan(x - E * (x - math.atan(x))))


def brush(s: float, f_max: float) -> float:
    """Fiala's polynomial, written out here: s - s^2 / (3 F) + s^3 / (27 F^2) up to 3 F."""
    a = abs(s)
    mag = f_max if a >= 3 * f_max else a - a * a / (3 * f_max) + a**3 / (27 * f_max**2)
    return math.copysign(mag, s)


# ------------------------------------------------------------------ pure-slip curves


@pytest.mark.parametrize("mu", [0.9, 0.4, 0.04])
def test_pure_slip_curves_are_the_formulas(mu: float) -> None:
    D = mu * FZ
    for kappa in np.linspace(-1.0, 1.0, 81):
        fx, fy = tire.fiala(kappa, 0.0, FZ, mu, C_K, C_A)
        # 1e-9 relative: the same polynomial, factored differently.
        assert fx == pytest.approx(brush(C_K * FZ * kappa, D), rel=1e-9, abs=1e-12), kappa
        assert fy == 0.0
        fx, fy = tire.magic_formula(kappa, 0.0, FZ, mu, C_K, C_A, **MF)
        assert fx == pytest.approx(magic(kappa, C_K, MF["C_x"], D, MF["E_x"], mu), rel=1e-12)
        assert fy == 0.0
    for alpha in np.linspace(-1.2, 1.2, 61):
        # The lateral force opposes the slide: F_y = -F(alpha).
        fx, fy = tire.fiala(0.0, alpha, FZ, mu, C_K, C_A)
        assert fy == pytest.approx(-brush(C_A * FZ * math.tan(alpha), D), rel=1e-9, abs=1e-12)
        assert fx == 0.0
        fx, fy = tire.magic_formula(0.0, alpha, FZ, mu, C_K, C_A, **MF)
        assert fy == pytest.approx(-magic(alpha, C_A, MF["C_y"], D, MF["E_y"], mu), rel=1e-12)
        assert fx == 0.0


@pytest.mark.parametrize("model", MODELS)
def test_small_slip_slopes_are_the_stiffnesses(model: str) -> None:
    law = MODELS[model]
    h = 1e-7  # central differences at 0: the curves are odd, so the error is O(h^2)
    dfx = (law(h, 0.0, FZ, 0.6)[0] - law(-h, 0.0, FZ, 0.6)[0]) / (2 * h)
    dfy = (law(0.0, h, FZ, 0.6)[1] - law(0.0, -h, FZ, 0.6)[1]) / (2 * h)
    assert dfx == pytest.approx(C_K * FZ, rel=1e-6)
    assert dfy == pytest.approx(-C_A * FZ, rel=1e-6)


@pytest.mark.parametrize("model", ["fiala", pytest.param("magic_formula", marks=pytest.mark.slow)])
@pytest.mark.parametrize(
    "mu", [*(pytest.param(m, marks=pytest.mark.slow) for m in (1.0, 0.3)), 0.05]
)
def test_peak_force_is_mu_times_the_load(model: str, mu: float) -> None:
    law = MODELS[model]
    kappas = np.linspace(0.0, 1.0, 20001)
    alphas = np.linspace(0.0, 1.5, 20001)
    fx = np.array([law(k, 0.0, FZ, mu)[0] for k in kappas])
    fy = np.array([-law(0.0, a, FZ, mu)[1] for a in alphas])
    # The grid finds the peak to its resolution (the curve is flat there): 1e-6 relative.
    assert fx.max() == pytest.approx(mu * FZ, rel=1e-6)
    assert fy.max() == pytest.approx(mu * FZ, rel=1e-6)
    assert fx.max() <= mu * FZ * (1 + 1e-12) and fy.max() <= mu * FZ * (1 + 1e-12)
    if model == "magic_formula":
        # The peak sits where the formula's argument reaches pi / 2, at y / B.
        B = C_K / (MF["C_x"] * mu)
        k_peak = tire.mf_peak_argument(MF["C_x"], MF["E_x"]) / B
        assert kappas[fx.argmax()] == pytest.approx(k_peak, abs=2e-4)
        # Beyond it the force falls (a sliding tire grips less than one at the peak).
        assert fx[-1] < 0.8 * fx.max()
    else:
        # Fiala slides fully from 3 mu F_z / C on, at exactly the peak.
        k_slide = 3 * mu / C_K
        assert law(k_slide, 0.0, FZ, mu)[0] == pytest.approx(mu * FZ, rel=1e-12)
        assert law(0.99 * k_slide, 0.0, FZ, mu)[0] < mu * FZ


@pytest.mark.parametrize("model", MODELS)
def test_forces_are_odd(model: str) -> None:
    law = MODELS[model]
    rng = np.random.default_rng(6)
    for kappa, alpha, fz, mu in zip(
        rng.uniform(-1, 1, 500),
        rng.uniform(-1.4, 1.4, 500),
        rng.uniform(0.0, 60.0, 500),
        rng.uniform(0.0, 1.2, 500),
        strict=True,
    ):
        fx, fy = law(kappa, alpha, fz, mu)
        # Both slips reversed: both forces reversed. Only the lateral slip reversed: the
        # longitudinal force stays, the lateral one flips (and vice versa). Exact: the laws
        # only use abs, copysign and odd functions.
        assert law(-kappa, -alpha, fz, mu) == pytest.approx((-fx, -fy), abs=1e-12)
        assert law(kappa, -alpha, fz, mu) == pytest.approx((fx, -fy), abs=1e-12)
        assert law(-kappa, alpha, fz, mu) == pytest.approx((-fx, fy), abs=1e-12)


@pytest.mark.parametrize("model", MODELS)
def test_combined_slip_stays_inside_the_friction_ellipse(model: str) -> None:
    law = MODELS[model]
    rng = np.random.default_rng(7)
    n = 5000
    worst = 0.0
    for kappa, alpha, fz, mu in zip(
        rng.uniform(-1, 1, n),
        rng.uniform(-1.5, 1.5, n),
        rng.uniform(0.0, 60.0, n),
        rng.uniform(0.0, 1.2, n),
        strict=True,
    ):
        fx, fy = law(kappa, alpha, fz, mu)
        if mu * fz > 0:
            # Both axes of the ellipse are mu F_z. 1e-12: rounding.
            ratio = math.hypot(fx / (mu * fz), fy / (mu * fz))
            assert ratio <= 1 + 1e-12, (kappa, alpha, fz, mu, ratio)
            worst = max(worst, ratio)
        else:
            assert (fx, fy) == (0.0, 0.0)
    assert worst > 0.999  # the samples do reach the boundary: the test is not vacuous


@pytest.mark.parametrize("model", MODELS)
def test_combined_slip_reduces_each_force(model: str) -> None:
    # A tire braking hard corners less, and one cornering hard drives less.
    law = MODELS[model]
    for kappa, alpha in ((0.05, 0.05), (0.02, 0.2), (0.3, 0.03)):
        fx, fy = law(kappa, alpha, FZ, 0.8)
        assert 0 < fx < law(kappa, 0.0, FZ, 0.8)[0]
        assert 0 < -fy < -law(0.0, alpha, FZ, 0.8)[1]


def test_no_load_or_no_friction_gives_no_force() -> None:
    for law in MODELS.values():
        assert law(0.3, 0.2, 0.0, 0.8) == (0.0, 0.0)
        assert law(0.3, 0.2, -5.0, 0.8) == (0.0, 0.0)
        assert law(0.3, 0.2, FZ, 0.0) == (0.0, 0.0)
        assert law(0.0, 0.0, FZ, 0.8) == (0.0, 0.0)


# ------------------------------------------------------------------ inverses and helpers


def test_inverses_recover_the_slip() -> None:
    f_max = 0.7 * FZ
    for frac in (0.01, 0.25, 0.5, 0.9, 0.999):
        s = tire.fiala_pure_inverse(frac * f_max, f_max)
        assert tire.fiala_pure(s, f_max) == pytest.approx(frac * f_max, rel=1e-12)
        assert tire.fiala_pure_inverse(-frac * f_max, f_max) == pytest.approx(-s, rel=1e-12)
        B, D = C_K / (MF["C_x"] * 0.7), f_max
        k = tire.mf_pure_inverse(frac * D, B, MF["C_x"], D, MF["E_x"])
        assert tire.mf_pure(k, B, MF["C_x"], D, MF["E_x"]) == pytest.approx(frac * D, rel=1e-9)
    with pytest.raises(ValueError):
        tire.fiala_pure_inverse(f_max, f_max)
    with pytest.raises(ValueError):
        tire.mf_pure_inverse(1.01, 1.0, 1.65, 1.0, 0.0)


@pytest.mark.parametrize(("C", "E"), [(1.65, 0.5), (1.3, -0.35), (1.9, 0.97), (1.2, -3.0)])
def test_mf_peak_argument_is_where_the_curve_peaks(C: float, E: float) -> None:
    y = tire.mf_peak_argument(C, E)
    h = 1e-6
    # The derivative of the formula vanishes there (central difference, O(h^2)).
    slope = (tire.mf_pure(y + h, 1.0, C, 1.0, E) - tire.mf_pure(y - h, 1.0, C, 1.0, E)) / (2 * h)
    assert abs(slope) < 1e-6
    assert tire.mf_pure(y, 1.0, C, 1.0, E) == pytest.approx(1.0, rel=1e-12)


def test_slip_ratio_and_angle() -> None:
    assert tire.slip_ratio(1.0, 0.9) == pytest.approx(0.1)  # driving: (r psi - v) / (r psi)
    assert tire.slip_ratio(0.9, 1.0) == pytest.approx(-0.1)  # braking: over the ground speed
    assert tire.slip_ratio(2.0, 0.0) == 1.0  # spinning in place
    assert tire.slip_ratio(0.0, 1.0) == -1.0  # locked
    assert tire.slip_ratio(0.0, 0.0) == 0.0
    # Driving backwards: the force (and so the slip) points backwards.
    assert tire.slip_ratio(-1.0, -0.9) == pytest.approx(-0.1)
    assert tire.slip_angle(0.1, 1.0) == pytest.approx(math.atan(0.1))
    assert tire.slip_angle(0.1, -1.0) == pytest.approx(math.atan(0.1))  # reversing
    assert tire.slip_angle(1e-3, 0.0) == pytest.approx(math.atan(0.1))  # the guard
    assert tire.slip_angle(0.0, 0.0) == 0.0


def test_relaxation_reaches_the_steady_slip_and_springs_at_rest() -> None:
    sigma, dt = 0.05, 1e-3
    u = 0.0
    for _ in range(2000):  # 2 s at 1 m/s: 40 relaxation lengths
        u = tire.relax(u, 0.02, 1.0, sigma, dt)
    assert u / sigma == pytest.approx(0.02, rel=1e-9)  # the slip V_s / V
    # At a standstill the deformation integrates the slip velocity: a spring, no division.
    u = tire.relax(0.0, 0.01, 0.0, sigma, dt)
    assert u == pytest.approx(1e-5)
    assert tire.relax(u, 0.0, 0.0, sigma, dt) == u  # and holds it (static friction)
    # Implicit: a huge step does not overshoot.
    assert 0 < tire.relax(0.0, 1.0, 100.0, sigma, 10.0) <= 1.0 * sigma / 100.0 * (1 + 1e-9)


@pytest.mark.parametrize("mu", [0.9, 0.2])
def test_utilisation_is_one_at_the_peak(mu: float) -> None:
    # Fiala: full sliding at 3 mu / c_kappa; the Magic Formula: its peak slip. Both grow
    # with the combined slip as a circle in stiffness-weighted slips.
    assert tire.fiala_utilisation(3 * mu / C_K, 0.0, mu, C_K, C_A) == pytest.approx(1.0)
    assert tire.fiala_utilisation(0.0, math.atan(3 * mu / C_A), mu, C_K, C_A) == pytest.approx(1.0)
    k_m = tire.mf_peak_argument(MF["C_x"], MF["E_x"]) * MF["C_x"] * mu / C_K
    a_m = tire.mf_peak_argument(MF["C_y"], MF["E_y"]) * MF["C_y"] * mu / C_A
    assert tire.mf_utilisation(k_m, 0.0, mu, C_K, C_A, **MF) == pytest.approx(1.0)
    assert tire.mf_utilisation(0.0, -a_m, mu, C_K, C_A, **MF) == pytest.approx(1.0)
    assert tire.mf_utilisation(0.6 * k_m, 0.8 * a_m, mu, C_K, C_A, **MF) == pytest.approx(1.0)
    assert tire.fiala_utilisation(0.0, 0.0, mu, C_K, C_A) == 0.0
    assert tire.fiala_utilisation(0.1, 0.0, 0.0, C_K, C_A) == math.inf


@pytest.mark.parametrize("model", ["fiala", "magic_formula"])
def test_the_hold_puts_a_sliding_slip_on_the_peak(model: str) -> None:
    # Past the peak the plant holds the patch's deformation at the slip where the law peaks,
    # along the same direction: its utilisation must be exactly 1 (rounding: 1e-12).
    rng = np.random.default_rng(5)
    if model == "fiala":
        util = lambda k, a, mu: tire.fiala_utilisation(k, a, mu, C_K, C_A)  # noqa: E731
        hold = tire.fiala_hold
    else:
        util = lambda k, a, mu: tire.mf_utilisation(k, a, mu, C_K, C_A, **MF)  # noqa: E731
        hold = tire.mf_hold
    kappa = rng.uniform(-1.0, 1.0, 2000)
    alpha = rng.uniform(-1.5, 1.5, 2000)
    mu = rng.choice([0.04, 0.1, 0.4, 0.9], 2000)
    rho = util(kappa, alpha, mu)
    slide = rho > 1.0
    assert slide.sum() > 1000
    held = util(*hold(kappa[slide], alpha[slide], rho[slide]), mu[slide])
    np.testing.assert_allclose(held, 1.0, rtol=1e-12, atol=0)
    # The earlier hold divided tan(alpha) by rho; under the Magic Formula that left it far
    # past the peak: 1.03 on ice (mu 0.04) at 0.3 rad, 1.95 at 1.2 rad on dry ground.
    if model == "magic_formula":
        for m, a, expected in ((0.04, 0.3, 1.031), (0.9, 1.2, 1.951)):
            r = util(0.0, a, m)
            assert util(0.0, math.atan(math.tan(a) / r), m) == pytest.approx(expected, abs=1e-3)


def _bits_equal(a: object, b: object) -> bool:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return bool(np.array_equal(a, b, equal_nan=True)) and bool(
        np.array_equal(np.signbit(a), np.signbit(b))
    )


def test_every_law_on_floats_gives_an_array_elements_bits() -> None:
    # A lone run evaluates the tyre laws on Python floats, a batch on arrays: a member's
    # numbers must not depend on which (tests/test_batch.py checks whole runs).
    rng = np.random.default_rng(3)
    n = 400
    kappa = np.concatenate([rng.uniform(-1, 1, n - 4), [0.0, -0.0, 1.0, -1.0]])
    alpha = np.concatenate([rng.uniform(-1.4, 1.4, n - 4), [0.0, -0.0, 0.3, -0.3]])
    fz = np.where(rng.random(n) < 0.1, 0.0, rng.uniform(0, 40, n))
    mu = np.where(rng.random(n) < 0.1, 0.0, rng.uniform(0.02, 1.2, n))
    rho = rng.uniform(1.0, 3.0, n)
    v = rng.normal(0, 2, (3, n))
    peak = tire.mf_peak_args(1.65, 0.5, 1.3, -0.35)
    peak_f = (float(peak[0]), float(peak[1]))
    laws = {
        "slip_ratio": (lambda a, b, *_: tire.slip_ratio(a, b, 0.01), (v[0], v[1])),
        "relax": (lambda u, s, r, *_: tire.relax(u, s, r, 0.05, 1e-3), (v[0], v[1], v[2])),
        "fiala_pure": (tire.fiala_pure, (v[0] * 30, fz * mu)),
        "fiala": (lambda k, a, f, m: tire.fiala(k, a, f, m, 12.0, 9.0), (kappa, alpha, fz, mu)),
        "fiala_utilisation": (
            lambda k, a, m: tire.fiala_utilisation(k, a, m, 12.0, 9.0),
            (kappa, alpha, mu),
        ),
        "fiala_hold": (tire.fiala_hold, (kappa, alpha, rho)),
        "mf_pure": (lambda s, d: tire.mf_pure(s, 8.0, 1.65, d, 0.5), (kappa, fz)),
        "magic_formula": (
            lambda k, a, f, m: tire.magic_formula(
                k, a, f, m, 12.0, 9.0, 1.65, 0.5, 1.3, -0.35, peak_f
            ),
            (kappa, alpha, fz, mu),
        ),
        "mf_utilisation": (
            lambda k, a, m: tire.mf_utilisation(k, a, m, 12.0, 9.0, 1.65, 0.5, 1.3, -0.35, peak_f),
            (kappa, alpha, mu),
        ),
        "mf_hold": (tire.mf_hold, (kappa, alpha, rho)),
    }
    for name, (law, args) in laws.items():
        with np.errstate(all="ignore"):
            whole = law(*args)
        for i in range(n):
            one = law(*(float(a[i]) for a in args))
            parts = one if isinstance(one, tuple) else (one,)
            columns = whole if isinstance(whole, tuple) else (whole,)
            for part, column in zip(parts, columns, strict=True):
                assert type(part) is float, (name, type(part))
                assert _bits_equal(part, column[i]), (name, i, part, column[i])


# ------------------------------------------------------------------ laws as classes


def test_each_tire_name_is_its_law_and_takes_plant_keys() -> None:
    assert {
        "coulomb": None,
        "fiala": tire.Fiala,
        "magic_formula": tire.MagicFormula,
    } == tire.TIRE_MODELS
    keys = {f.name for f in dataclasses.fields(MujocoParams)}
    for law in (tire.Fiala, tire.MagicFormula):
        assert set(law.PARAMS) <= keys
    assert MujocoParams(tire="fiala").ignored().keys() == {"mf_C_x", "mf_E_x", "mf_C_y", "mf_E_y"}
    assert not MujocoParams(tire="magic_formula").ignored()
    assert all(k.startswith(("tire_", "mf_")) for k in MujocoParams().ignored())


def test_law_classes_are_their_functions_on_columns_and_on_a_members_floats() -> None:
    rng = np.random.default_rng(11)
    B = 6
    kappa, alpha = rng.uniform(-0.5, 0.5, (B, 2)), rng.uniform(-0.6, 0.6, (B, 2))
    fz, mu = rng.uniform(0.0, 40.0, (B, 2)), rng.uniform(0.05, 1.0, (B, 2))
    rho = rng.uniform(1.0, 3.0, (B, 2))
    c_k, c_a = rng.uniform(5, 20, (B, 1)), rng.uniform(5, 20, (B, 1))
    shape = [rng.uniform(1.2, 1.8, (B, 1)), rng.uniform(-1, 0.9, (B, 1))] * 2
    laws = {
        "fiala": (tire.Fiala(c_k, c_a), (c_k, c_a), tire.fiala, tire.fiala_utilisation,
                  tire.fiala_hold),
        "magic_formula": (tire.MagicFormula(c_k, c_a, *shape), (c_k, c_a, *shape),
                          tire.magic_formula, tire.mf_utilisation, tire.mf_hold),
    }  # fmt: skip
    for law, params, force, util, hold in laws.values():
        assert np.array_equal(law.force(kappa, alpha, fz, mu), force(kappa, alpha, fz, mu, *params))
        assert np.array_equal(law.utilisation(kappa, alpha, mu), util(kappa, alpha, mu, *params))
        assert np.array_equal(law.hold(kappa, alpha, rho), hold(kappa, alpha, rho))
        fx, fy = law.force(kappa, alpha, fz, mu)
        u = law.utilisation(kappa, alpha, mu)
        for i in range(B):
            one = law.member(i)
            for j in range(2):
                args = (float(kappa[i, j]), float(alpha[i, j]))
                got = one.force(*args, float(fz[i, j]), float(mu[i, j]))
                assert all(type(v) is float for v in got)
                assert got == (fx[i, j], fy[i, j])
                assert one.utilisation(*args, float(mu[i, j])) == u[i, j]
