"""The CAN bench interface: the DBC, the CAN driver, the simulated bench box.

Importing this package registers the drivers ``can`` (:class:`CanThrottleDriver`,
any python-can bus) and ``simulated-can`` (:class:`SimulatedCanThrottle`, the simulated
bench box on the virtual bus, in lockstep).
"""

from hardware.base import register_driver
from hardware.can.benchbox import SimulatedBenchBox
from hardware.can.codec import (
    BoxFault,
    CodecError,
    Command,
    DecodedFrame,
    Status,
    ThrottleCodec,
    dbc_path,
    load_database,
)
from hardware.can.crc import crc8_sae_j1850, frame_crc
from hardware.can.driver import CanThrottleDriver
from hardware.can.e2e import E2EReceiver, Supervision
from hardware.can.inject import FaultPlan, FaultyBus
from hardware.can.virtual import SimulatedCanThrottle, make_simulated_can_pair

register_driver("can", CanThrottleDriver)
register_driver("simulated-can", SimulatedCanThrottle)

__all__ = [
    "BoxFault",
    "CanThrottleDriver",
    "CodecError",
    "Command",
    "DecodedFrame",
    "E2EReceiver",
    "FaultPlan",
    "FaultyBus",
    "SimulatedBenchBox",
    "SimulatedCanThrottle",
    "Status",
    "Supervision",
    "ThrottleCodec",
    "crc8_sae_j1850",
    "dbc_path",
    "frame_crc",
    "load_database",
    "make_simulated_can_pair",
]
