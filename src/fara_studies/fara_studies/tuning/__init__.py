"""``fara study tuning``: every law tuned with the same budget (see :mod:`.study`)."""

from fara_studies.tuning.study import TuningStudy

__all__ = ['TuningStudy']
