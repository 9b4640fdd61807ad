"""``fara study``: what the paper's claims are worth, run by run (no ROS import).

A study is a list of :class:`~fara_bringup.study.run.RunSpec` (plain data, seeded), executed
by :mod:`fara_bringup.study.runner` on local processes or a Dask cluster, and a report made
from the records (:mod:`fara_bringup.study.report`).
"""

from __future__ import annotations

from fara_bringup.study.ablation import AblationStudy
from fara_bringup.study.common import Study
from fara_bringup.study.delay import DelayStudy
from fara_bringup.study.epsilon import EpsilonStudy
from fara_bringup.study.robustness import RobustnessStudy
from fara_bringup.study.sensing import SensingStudy
from fara_bringup.study.settling import SettlingStudy
from fara_bringup.study.tuning import TuningStudy

STUDIES: dict[str, Study] = {s.name: s for s in (
    SettlingStudy(), RobustnessStudy(), DelayStudy(), SensingStudy(), EpsilonStudy(),
    AblationStudy(), TuningStudy())}
"""Studies by name, in the order ``fara study --help`` lists them."""

__all__ = ['STUDIES', 'Study']
