"""Start-up calibration (thesis §5): sensor scaling, dead-zone edges and gains.

Every experiment is a sample-by-sample command generator (:mod:`.experiment`) with a
pure analysis; the runner that plays them on a driver lives in ``app``.

* :mod:`.scaling` — volts→degrees, stops, limp-home reading, redundant sensor;
* :mod:`.steps` — the open-loop (eqs. 5.1–5.4) and closed-loop (5.5–5.8) step methods;
* :mod:`.fast` — the controller method (closed-loop triangle sweep of both sides, then a
  regression of the measured current on the torque balance incl. inertia);
* :mod:`.emf` — the sweep's angle re-read through the armature (back-EMF integrated from
  the current and voltage, anchored to the sensor's readings), and ``R`` with it;
* :mod:`.estimates` — estimate values, the truth fit of eq. 5.1 on a simulated unit, and
  the calibration memory of the split scheme.
"""

from core.calibration.emf import EmfAngle, emf_angle
from core.calibration.estimates import (
    DATASHEET,
    SIDES,
    CalibrationMemory,
    DeadZoneEstimate,
    SideResult,
    truth_fit,
)
from core.calibration.experiment import Experiment, Observation, Schedule, Trace, TraceRecorder
from core.calibration.fast import SweepExperiment, SweepPlan, analyse_sweep, resistance_from_trace
from core.calibration.scaling import (
    CalibrationError,
    ScalingPlan,
    SensorScaling,
    analyse_scaling,
    observe,
)
from core.calibration.steps import (
    CLOSED_LOOP,
    OPEN_LOOP,
    Segment,
    StepExperiment,
    StepPlan,
    analyse_steps,
    step_values,
)

METHODS = ("open-loop", "closed-loop", "controller")

__all__ = [
    "CLOSED_LOOP",
    "DATASHEET",
    "METHODS",
    "OPEN_LOOP",
    "SIDES",
    "CalibrationError",
    "CalibrationMemory",
    "DeadZoneEstimate",
    "EmfAngle",
    "Experiment",
    "Observation",
    "ScalingPlan",
    "Schedule",
    "Segment",
    "SensorScaling",
    "SideResult",
    "StepExperiment",
    "StepPlan",
    "SweepExperiment",
    "SweepPlan",
    "Trace",
    "TraceRecorder",
    "analyse_scaling",
    "analyse_steps",
    "analyse_sweep",
    "emf_angle",
    "observe",
    "resistance_from_trace",
    "step_values",
    "truth_fit",
]
