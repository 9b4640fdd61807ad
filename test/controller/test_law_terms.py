"""Every term of every law, pinned: one step of each law against eq 17, 29, 30 (and the CTC PD).

The expected values are evaluated joint by joint (plain floats, no helper of the
package under test), at several states chosen so that each term is far from negligible: the
proposed law with the guard active and inactive, both signs of e, e_dot and s. A changed sign,
exponent, coefficient or a dropped term moves the command by far more than the tolerance.
Gains are the defaults and a second set in which no two gains or exponents coincide (with the
defaults rho1 = rho2 and psi3 = kappa3, a swap would go unseen).
"""

from __future__ import annotations

import numpy as np
import pytest

from fara_common.model import RobotModel
from fara_common.trajectory import CosineReference
from fara_controller.laws import TrackingController, make_law
from fara_controller.laws.ctc import CtcGains
from fara_controller.laws.nftsmc import NftsmcGains
from fara_controller.laws.proposed import ProposedGains
from fara_controller.laws.smc import SmcGains

REL = 1e-12
QDD_REF = [0.3, -0.7, 1.1]


def sgn(x: float) -> float:
    return float(x > 0) - float(x < 0)


def spow(x: float, a: float) -> float:
    """|x|^a sign(x), written out."""
    return abs(x) ** a * sgn(x)


# --- the proposed law, eq 13 and eq 17 (with the documented corrections) -------------------

def eq17_joint(e: float, ed: float, qdd: float, g: ProposedGains) -> tuple[float, float, bool]:
    """(v, s, guard) of one joint, eq 13 and eq 17 written out."""
    y = g.psi1 * abs(e) ** g.mu1 * sgn(e) + ed
    s = e + (1.0 / g.kappa1 ** (1.0 / g.rho1)) * abs(y) ** (1.0 / g.rho1) * sgn(y)
    guard = abs(y) < g.epsilon
    y_used = g.epsilon if guard else abs(y)
    eq_part1 = g.psi1 * g.mu1 * abs(e) ** (g.mu1 - 1.0) * ed
    eq_part2 = g.kappa1 ** (1.0 / g.rho1) * g.rho1 * y_used ** (1.0 - 1.0 / g.rho1) * ed
    reach = g.kappa2 * (1.0 + g.psi2**2 * abs(s) ** (2.0 * (1.0 - g.rho2))) \
        * abs(s) ** g.rho2 * sgn(s)
    return qdd - eq_part1 - eq_part2 - reach, s, guard


PROPOSED_GAINS = [
    ProposedGains(),
    ProposedGains(psi1=0.7, kappa1=2.3, mu1=1.7, rho1=0.75, psi2=4.0, kappa2=15.0, rho2=0.55,
                  epsilon=3e-3),
]


def proposed_states(g: ProposedGains) -> list[tuple[list[float], list[float]]]:
    """(e, e_dot) per joint: generic states, and one with |Y| just below epsilon on joint 1
    (guard active, the guarded term dominant) and just above it on joint 2."""
    e_g = [2e-3, -1.5e-3, 0.04]
    y_of = [0.5 * g.epsilon, -1.5 * g.epsilon, 0.0]
    ed_g = [y - g.psi1 * spow(e, g.mu1) for e, y in zip(e_g, y_of)]
    ed_g[2] = -0.3
    return [
        ([0.05, -0.02, 0.003], [-0.1, 0.25, 0.01]),
        ([-0.3, 0.12, -0.007], [0.4, -0.05, -0.02]),
        (e_g, ed_g),
    ]


@pytest.mark.parametrize('gains', PROPOSED_GAINS, ids=['table2', 'distinct'])
def test_proposed_command_is_eq17_term_by_term(gains: ProposedGains) -> None:
    law = make_law('proposed', gains)
    saw_guard = set()
    for e, ed in proposed_states(gains):
        out = law.command(np.array(e), np.array(ed), np.array(QDD_REF))
        for j in range(3):
            v, s, guard = eq17_joint(e[j], ed[j], QDD_REF[j], gains)
            assert out.v[j] == pytest.approx(v, rel=REL, abs=1e-15), (e, ed, j)
            assert out.s[j] == pytest.approx(s, rel=REL, abs=1e-15)
            assert bool(out.guard_active[j]) == guard
            saw_guard.add(guard)
    assert saw_guard == {True, False}


def test_proposed_state_set_exercises_every_term() -> None:
    # Each term of eq 17 contributes at least 1e-6 of |v| somewhere in the state set, so a
    # relative tolerance of 1e-12 sees it dropped, scaled or sign-flipped.
    g = ProposedGains()
    worst = {'psi1_mu1': 0.0, 'guarded': 0.0, 'reach': 0.0}
    for e, ed in proposed_states(g):
        for j in range(3):
            v, s, guard = eq17_joint(e[j], ed[j], QDD_REF[j], g)
            y = g.psi1 * spow(e[j], g.mu1) + ed[j]
            y_used = g.epsilon if guard else abs(y)
            s_j = law_s(e[j], ed[j], g)
            terms = {
                'psi1_mu1': g.psi1 * g.mu1 * abs(e[j]) ** (g.mu1 - 1.0) * ed[j],
                'guarded': g.kappa1 ** (1 / g.rho1) * g.rho1 * y_used ** (1 - 1 / g.rho1) * ed[j],
                'reach': g.kappa2 * (1 + g.psi2**2 * abs(s_j) ** (2 * (1 - g.rho2)))
                * spow(s_j, g.rho2),
            }
            for k, term in terms.items():
                worst[k] = max(worst[k], abs(term) / max(abs(v), 1e-300))
    assert min(worst.values()) > 1e-6


def law_s(e: float, ed: float, g: ProposedGains) -> float:
    return eq17_joint(e, ed, 0.0, g)[1]


# --- SMC, eq 29 ---------------------------------------------------------------------------

SMC_GAINS = [SmcGains(), SmcGains(psi3=7.0, kappa3=13.0, kappa4=3.5)]
BASE_STATES = [
    ([0.05, -0.02, 0.003], [-0.1, 0.25, 0.01]),
    ([-0.3, 0.12, -0.007], [0.4, -0.05, -0.02]),
    ([1e-4, -2e-4, 0.2], [-5e-4, 3e-3, -1.5]),
]


def eq29_joint(e: float, ed: float, qdd: float, g: SmcGains) -> tuple[float, float]:
    s = ed + g.psi3 * e
    tau_eq = qdd - g.psi3 * ed  # the -H of eq 29 is in the torque (V^-1 (v - H))
    tau_r = -(g.kappa3 * s + g.kappa4 * sgn(s))
    return tau_eq + tau_r, s


@pytest.mark.parametrize('gains', SMC_GAINS, ids=['default', 'distinct'])
def test_smc_command_is_eq29_term_by_term(gains: SmcGains) -> None:
    law = make_law('smc', gains)
    for e, ed in BASE_STATES:
        out = law.command(np.array(e), np.array(ed), np.array(QDD_REF))
        for j in range(3):
            v, s = eq29_joint(e[j], ed[j], QDD_REF[j], gains)
            assert out.v[j] == pytest.approx(v, rel=REL)
            assert out.s[j] == pytest.approx(s, rel=REL)
        assert not out.guard_active.any()


# --- NFTSMC, eq 30 (the documented standard reading) --------------------------------------

NFTSMC_GAINS = [NftsmcGains(), NftsmcGains(psi4=0.35, kappa5=6.0, kappa6=2.5, q=7, p=5)]


def eq30_joint(e: float, ed: float, qdd: float, g: NftsmcGains) -> tuple[float, float]:
    r = g.q / g.p
    s = e + g.psi4 * abs(ed) ** r * sgn(ed)
    tau_eq = qdd - (g.p / (g.q * g.psi4)) * abs(ed) ** (2.0 - r) * sgn(ed)
    tau_r = -(g.kappa5 * s + g.kappa6 * sgn(s))
    return tau_eq + tau_r, s


@pytest.mark.parametrize('gains', NFTSMC_GAINS, ids=['default', 'distinct'])
def test_nftsmc_command_is_eq30_term_by_term(gains: NftsmcGains) -> None:
    law = make_law('nftsmc', gains)
    # zeros on each joint (s = 0 and e_dot = 0: the sign terms' zero must be 0), -0.0 too
    zeros = [([0.0, 0.02, -0.0], [0.0, -0.0, 0.3]), ([0.0, 0.0, 0.0], [0.0, 0.0, 0.0])]
    for e, ed in BASE_STATES + zeros:
        out = law.command(np.array(e), np.array(ed), np.array(QDD_REF))
        for j in range(3):
            v, s = eq30_joint(e[j], ed[j], QDD_REF[j], gains)
            assert out.v[j] == pytest.approx(v, rel=REL)
            assert out.s[j] == pytest.approx(s, rel=REL)


# --- the torque: V^+ (v - H) + tau_ob, saturation -----------------------------------------

@pytest.fixture(scope='module')
def model() -> RobotModel:
    return RobotModel()


def torque_by_hand(model: RobotModel, q, qd, v, psi_hat, use_obs: bool) -> np.ndarray:
    """tau = M_c v + C_c qd + G_c (+ psi_hat): M from CRBA, C qd + G from the Coriolis matrix
    and the gravity vector (not RNEA, the function under test)."""
    m = model.mass_matrix(q)
    c = model.coriolis_matrix(q, qd)
    g = model.gravity(q)
    tau = [sum(m[i][j] * v[j] for j in range(3)) + sum(c[i][j] * qd[j] for j in range(3)) + g[i]
           for i in range(3)]
    if use_obs:
        tau = [tau[i] + psi_hat[i] for i in range(3)]
    return np.array(tau)


LAW_CASES = [
    (make_law('proposed'), True),
    (make_law('smc', SMC_GAINS[1]), False),
    (make_law('nftsmc', NFTSMC_GAINS[1]), False),
    (make_law('ctc'), True),
]
T_S = 1.3
REFERENCE = CosineReference((0.5, 0.3, 0.2), (0.5, 1.0, 1.3))


def reference_by_hand(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Eq 28 written out: A (cos(w t) - 1), -A w sin(w t), -A w^2 cos(w t)."""
    a, w = np.array([0.5, 0.3, 0.2]), np.array([0.5, 1.0, 1.3])
    return a * (np.cos(w * t) - 1), -a * w * np.sin(w * t), -a * w**2 * np.cos(w * t)


@pytest.mark.parametrize('law,uses_obs', LAW_CASES, ids=['proposed', 'smc', 'nftsmc', 'ctc'])
@pytest.mark.parametrize('use_observer', [True, False])
def test_torque_is_inverse_dynamics_of_the_command_plus_observer_term(
    model: RobotModel, law, uses_obs: bool, use_observer: bool
) -> None:
    limits = np.array([1e6, 1e6, 1e6])
    ctl = TrackingController(model, law, limits, use_observer=use_observer,
                             reference=REFERENCE)
    q, qd = np.array([0.2, -0.4, 0.9]), np.array([0.3, -0.2, 0.5])
    psi_hat = np.array([3.0, -40.0, 12.5])
    ref, step = ctl.step(q, qd, T_S, psi_hat)
    q_d, qd_d, qdd_d = reference_by_hand(T_S)
    for got, want in zip(ref, (q_d, qd_d, qdd_d)):
        assert got == pytest.approx(want, rel=1e-14, abs=1e-15)
    v = law.command(q - q_d, qd - qd_d, qdd_d).v
    expected = torque_by_hand(model, q, qd, v, psi_hat, uses_obs and use_observer)
    assert step.tau_raw_nm == pytest.approx(expected, rel=1e-10, abs=1e-9)
    assert np.array_equal(step.tau_nm, step.tau_raw_nm)
    # The observer term is large here (40 N m), so its sign or its absence is visible.
    without = torque_by_hand(model, q, qd, v, psi_hat, False)
    assert np.abs(expected - without).max() == pytest.approx(
        40.0 if uses_obs and use_observer else 0.0, abs=1e-9)


def test_the_observer_term_can_be_given_to_a_law_without_it(model: RobotModel) -> None:
    """Ablation: SMC with tau_ob = psi_hat added, off again with use_observer false."""
    law = make_law('smc')
    q, qd, psi_hat = np.array([0.2, -0.4, 0.9]), np.array([0.3, -0.2, 0.5]), np.array(
        [3.0, -40.0, 12.5])
    plain = TrackingController(model, law, np.full(3, 1e6)).step(q, qd, T_S, psi_hat)[1]
    given = TrackingController(model, law, np.full(3, 1e6), observer_term=True)
    assert given.step(q, qd, T_S, psi_hat)[1].tau_raw_nm == pytest.approx(
        plain.tau_raw_nm + psi_hat, rel=1e-14)
    off = TrackingController(model, law, np.full(3, 1e6), use_observer=False,
                             observer_term=True)
    assert off.step(q, qd, T_S, psi_hat)[1].tau_raw_nm.tolist() == plain.tau_raw_nm.tolist()


def test_saturation_clips_each_joint_to_its_limit(model: RobotModel) -> None:
    limits = np.array([5.0, 7.0, 3.0])
    ctl = TrackingController(model, make_law('smc'), limits,
                             reference=CosineReference((-0.4, 0.6, 0.1), (1.0, 1.0, 1.0)))
    q, qd = np.array([0.2, -0.4, 0.9]), np.array([0.3, -0.2, 0.5])
    _, step = ctl.step(q, qd, 3.0, np.zeros(3))
    raw = step.tau_raw_nm
    assert np.all(np.abs(raw) > limits)  # every joint beyond its limit here
    assert step.tau_nm.tolist() == (np.sign(raw) * limits).tolist()
    assert step.saturated.all()
    assert ctl.counters.saturated.tolist() == [1, 1, 1]


# --- the computed-torque PD baseline (not in the paper) -----------------------------------

@pytest.mark.parametrize('gains', [CtcGains(), CtcGains(kp=2.5e5, kd=1e3)],
                         ids=['default', 'stiff'])
def test_ctc_command_is_the_pd_term_by_term(gains: CtcGains) -> None:
    law = make_law('ctc', gains)
    assert law.uses_observer
    for e, ed in BASE_STATES:
        out = law.command(np.array(e), np.array(ed), np.array(QDD_REF))
        for j in range(3):
            assert out.v[j] == pytest.approx(QDD_REF[j] - gains.kd * ed[j] - gains.kp * e[j],
                                             rel=REL)
            assert out.s[j] == pytest.approx(ed[j] + gains.kp / gains.kd * e[j], rel=REL)


@pytest.mark.parametrize('name', ['proposed', 'smc', 'nftsmc', 'ctc'])
def test_a_law_on_rows_is_its_command_row_by_row(name: str) -> None:
    """``command`` of (rows, 3) arrays (the studies) is, row by row, its command of each
    3-vector, to the bit."""
    law = make_law(name)
    rng = np.random.default_rng(3)
    scale = 10.0 ** rng.uniform(-9, 0, (50, 1))
    e, ed, qdd = rng.normal(0, 1, (50, 3)) * scale, rng.normal(0, 10, (50, 3)) * scale, \
        rng.normal(0, 1, (50, 3))
    batch = law.command(e, ed, qdd)
    for i in range(50):
        row = law.command(e[i], ed[i], qdd[i])
        assert batch.v[i].tolist() == row.v.tolist()
        assert batch.s[i].tolist() == row.s.tolist()
        assert batch.guard_active[i].tolist() == row.guard_active.tolist()


@pytest.mark.parametrize('name', ['proposed', 'nftsmc'])
def test_a_power_that_overflows_stays_on_its_joint(name: str) -> None:
    """No exception, the joint's command non-finite (the torque step then keeps the last
    torque), the other joints untouched."""
    law = make_law(name)
    huge = law.command(np.array([1e300, 0.0, 0.0]), np.array([1e300, 1e300, 0.0]), np.zeros(3))
    assert not np.isfinite(huge.v[:2]).any() and np.isfinite(huge.v[2])
