"""Safety supervision (SPEC §6): the level-2 supervisor and the limp-home self-test.

Pure logic, no I/O and no clocks: the runtime feeds it one sample at a time and acts on
its verdict (motor off, latched until an operator resets it).
"""

from core.safety.config import (
    DEG_PER_PCT_ANGLE,
    SafetyConfigError,
    SafetyFault,
    SupervisorConfig,
)
from core.safety.selftest import (
    LimpHomeResult,
    LimpHomeTest,
    LimpHomeTestConfig,
    SelfTestState,
)
from core.safety.supervisor import Supervisor

__all__ = [
    "DEG_PER_PCT_ANGLE",
    "LimpHomeResult",
    "LimpHomeTest",
    "LimpHomeTestConfig",
    "SafetyConfigError",
    "SafetyFault",
    "SelfTestState",
    "Supervisor",
    "SupervisorConfig",
]
