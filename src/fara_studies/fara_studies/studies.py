"""The studies of ``fara study``, by name.

A study is a list of :class:`~fara_studies.run.RunSpec` (plain data, seeded), executed
by :mod:`fara_studies.runner` on local processes or a Dask cluster, and a report made
from the records (:mod:`fara_studies.report`).
"""

from __future__ import annotations

from fara_studies.ablation import AblationStudy
from fara_studies.common import Study
from fara_studies.delay import DelayStudy
from fara_studies.epsilon import EpsilonStudy
from fara_studies.robustness import RobustnessStudy
from fara_studies.sensing import SensingStudy
from fara_studies.settling import SettlingStudy
from fara_studies.tuning import TuningStudy

STUDIES: dict[str, Study] = {s.name: s for s in (
    SettlingStudy(), RobustnessStudy(), DelayStudy(), SensingStudy(), EpsilonStudy(),
    AblationStudy(), TuningStudy())}
"""Studies by name, in the order ``fara study --help`` lists them."""

__all__ = ['STUDIES', 'Study']
