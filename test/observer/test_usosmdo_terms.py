"""Every term of the observer update, pinned: eq 9 (with the documented + sign) written out.

Explicit Euler from sample k-1 to k, joint by joint with :mod:`math`, with the dynamics of
sample k-1 (its q, qd and the torque held over the interval). The states give both signs of
the innovation e and e = 0, and gains in which xi1, xi2 and gamma differ.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from fara_common.model import RobotModel
from fara_observer.observer import ObserverGains, Usosmdo

DT = 1e-3


def sgn(x: float) -> float:
    return float(x > 0) - float(x < 0)


def eq9_step(y2_hat, y3_hat, e, accel, g: ObserverGains, h: float):
    """One Euler step of eq 9 per joint: returns (y2_hat, y3_hat) at sample k."""
    y2_new, y3_new = [], []
    for j in range(3):
        ej = e[j]
        psi1 = math.sqrt(abs(ej)) * sgn(ej) + g.gamma * abs(ej) ** 1.5 * sgn(ej)
        psi2 = 0.5 * sgn(ej) + 2.0 * g.gamma * ej + 1.5 * g.gamma**2 * ej * ej * sgn(ej)
        y2_new.append(y2_hat[j] + h * (accel[j] + y3_hat[j] + g.xi1 * psi1))
        y3_new.append(y3_hat[j] + h * g.xi2 * psi2)
    return y2_new, y3_new


@pytest.fixture(scope='module')
def model() -> RobotModel:
    return RobotModel()


@pytest.mark.parametrize('gains', [ObserverGains(), ObserverGains(xi1=5.0, xi2=25.0, gamma=3.0)],
                         ids=['table2', 'distinct'])
def test_update_is_eq9_written_out(model: RobotModel, gains: ObserverGains) -> None:
    y3_0 = np.array([0.5, -1.0, 2.0])
    obs = Usosmdo(model, gains, y3_hat0=y3_0)
    samples = [
        (np.array([0.1, 0.2, 0.3]), np.array([0.01, -0.02, 0.03]), np.zeros(3)),
        (np.array([0.11, 0.19, 0.31]), np.array([0.05, -0.06, 0.03]),
         np.array([1.0, 30.0, 5.0])),
        (np.array([0.12, 0.185, 0.33]), np.array([0.04, -0.02, 0.01]),
         np.array([-4.0, 12.0, -7.0])),
        (np.array([0.125, 0.18, 0.34]), np.array([0.02, 0.01, -0.05]),
         np.array([2.0, -9.0, 3.0])),
    ]
    # First sample: y2_hat takes the measured velocity, y3_hat its initial value.
    q, qd, _ = samples[0]
    out = obs.update(q, qd, np.full(3, 99.0), DT)
    assert obs.y2_hat.tolist() == qd.tolist()
    assert out.tolist() == y3_0.tolist()
    y2, y3 = qd.tolist(), y3_0.tolist()
    prev_q, prev_qd = q, qd
    signs = set()
    for q, qd, tau_prev in samples[1:]:
        e = [prev_qd[j] - y2[j] for j in range(3)]
        signs |= {sgn(x) for x in e}
        accel = model.forward_dynamics(prev_q, prev_qd, tau_prev)  # V tau + H at sample k-1
        y2, y3 = eq9_step(y2, y3, e, accel, gains, DT)
        out = obs.update(q, qd, tau_prev, DT)
        assert obs.y2_hat == pytest.approx(y2, rel=1e-13, abs=1e-15)
        assert out == pytest.approx(y3, rel=1e-13, abs=1e-15)
        prev_q, prev_qd = q, qd
    assert signs >= {-1, 1}
    # The reported torque is psi_hat = -M_c(q_k) y3_hat_k (N m).
    m = model.mass_matrix(prev_q)
    expected = [-sum(m[i][j] * y3[j] for j in range(3)) for i in range(3)]
    assert obs.disturbance_torque_nm() == pytest.approx(expected, rel=1e-13)


def test_every_observer_term_moves_the_update(model: RobotModel) -> None:
    # At this innovation each term of Psi1 and Psi2 changes y2_hat or y3_hat by far more than
    # the tolerance above, so none of them can be dropped or re-signed unseen.
    g = ObserverGains()
    e = 2e-3
    terms_y2 = [DT * g.xi1 * math.sqrt(e), DT * g.xi1 * g.gamma * e**1.5]
    terms_y3 = [DT * g.xi2 * 0.5, DT * g.xi2 * 2 * g.gamma * e,
                DT * g.xi2 * 1.5 * g.gamma**2 * e**2]
    assert min(terms_y2) > 1e-7 and min(terms_y3) > 1e-7
