"""The paper's control laws and the computed-torque PD baseline, as plain NumPy modules (no
ROS import)."""

from fara_controller.laws.base import ControlLaw, LawOutput
from fara_controller.laws.ctc import CtcGains, CtcLaw
from fara_controller.laws.nftsmc import NftsmcGains, NftsmcLaw
from fara_controller.laws.proposed import ProposedGains, ProposedLaw
from fara_controller.laws.smc import SmcGains, SmcLaw
from fara_controller.laws.tracking import ControlStep, StepCounters, TrackingController

LAWS = {law.name: law for law in (ProposedLaw, SmcLaw, NftsmcLaw, CtcLaw)}
"""Law classes by the name used on the command line and in the ``controller`` parameter."""

__all__ = [
    'LAWS',
    'ControlLaw',
    'ControlStep',
    'CtcGains',
    'CtcLaw',
    'LawOutput',
    'NftsmcGains',
    'NftsmcLaw',
    'ProposedGains',
    'ProposedLaw',
    'SmcGains',
    'SmcLaw',
    'StepCounters',
    'TrackingController',
]
