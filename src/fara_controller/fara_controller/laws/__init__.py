"""The paper's control laws and the computed-torque PD baseline, each a compiled command (no ROS
import)."""

from fara_controller.laws import ctc, nftsmc, proposed, smc
from fara_controller.laws.ctc import CtcGains
from fara_controller.laws.law_kernel import Law, LawOutput, LawSpec
from fara_controller.laws.nftsmc import NftsmcGains
from fara_controller.laws.proposed import ProposedGains
from fara_controller.laws.smc import SmcGains
from fara_controller.laws.tracking import ControlStep, StepCounters, TrackingController

LAWS: dict[str, LawSpec] = {m.LAW.name: m.LAW for m in (proposed, smc, nftsmc, ctc)}
"""The laws by the name used on the command line and in the ``controller`` parameter."""


def make_law(name: str, gains: object = None) -> Law:
    """The law ``name`` with ``gains`` (an instance of its gains dataclass; default gains if
    None)."""
    return Law(LAWS[name], gains)


__all__ = [
    'LAWS',
    'ControlStep',
    'CtcGains',
    'Law',
    'LawOutput',
    'LawSpec',
    'NftsmcGains',
    'ProposedGains',
    'SmcGains',
    'StepCounters',
    'TrackingController',
    'make_law',
]
