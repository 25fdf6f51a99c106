"""Static map from the dead-zone sweep, against the simulated unit's friction-free map."""

import numpy as np
import pytest

from core.identification import up_down_sweep
from core.identification.deadzone import ExperimentDataError
from core.identification.staticmap import static_map_from_sweep
from core.plant import resolve_unit
from core.plant.dynamics import PlantModel
from hardware.simulated import SimulatedThrottle


@pytest.mark.parametrize("address", ["nominal", "spread:0:3"])
def test_the_sweep_gives_the_units_static_map_on_both_sides(address):
    """Noise and stick-slip friction on: the mean of the rising and falling branches is
    the friction-free holding voltage, the spring map's rise beyond the edges (which
    grows faster than linear above: Table 2's larger gains further out)."""
    unit = resolve_unit(address)
    sig = up_down_sweep(-2.2, 1.6, 0.2, 0.5)
    u = np.array([sig.next() for _ in range(sig.n_samples)])
    drv = SimulatedThrottle(unit, seed=4)
    theta = np.empty_like(u)
    for k, v in enumerate(u):
        theta[k] = drv.read().sensor1_deg
        drv.write(float(v))
        drv.step()
    th0 = unit.limp_home_deg
    smap = static_map_from_sweep(u, theta, th0, unit.b_u_v, unit.b_l_v)
    truth = PlantModel.from_unit(unit)
    above = np.array(smap.above_offsets_deg[1:])
    got_above = np.array(smap.above_rise_v[1:])
    want_above = np.array([truth.static_voltage_v(th0 + o) for o in above]) - unit.b_u_v
    below = np.array(smap.below_offsets_deg[1:])
    got_below = np.array(smap.below_rise_v[1:])
    want_below = unit.b_l_v - np.array([truth.static_voltage_v(th0 - o) for o in below])
    assert above.max() > 20.0 and below.max() > 8.0  # the sweep covered both sides
    np.testing.assert_allclose(got_above, want_above, atol=0.02)
    np.testing.assert_allclose(got_below, want_below, atol=0.05)
    assert np.all(np.diff(smap.above_rise_v) >= 0) and np.all(np.diff(smap.below_rise_v) >= 0)


def test_a_sweep_that_does_not_reach_a_side_is_refused():
    u = np.concatenate([np.linspace(0.0, 1.6, 5000), np.linspace(1.6, 0.0, 5000)])
    theta = 17.5 + np.clip(u - 1.05, 0.0, None) * 95.0
    with pytest.raises(ExperimentDataError, match="below limp-home"):
        static_map_from_sweep(u, theta, 17.5, 1.05, -1.2)
    with pytest.raises(ValueError, match="bin_deg"):
        static_map_from_sweep(u, theta, 17.5, 1.05, -1.2, bin_deg=0.0)
