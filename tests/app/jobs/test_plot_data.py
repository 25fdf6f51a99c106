"""Identification and design jobs over REST carry the dashboard's curves in their metrics."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tests.app.api.conftest import Api, register_unit
from tests.app.jobs.fixtures import lapi, start, wait

__all__ = ["lapi"]


@pytest.mark.slow
def test_identification_and_design_runs_carry_their_plots(lapi: Api) -> None:
    api = lapi
    unit_id = register_unit(api)
    ident = wait(api, start(api, unit_id, "identification", prbs_samples=6000).json()["id"])
    assert ident["status"] == "done", ident["error"]
    plots = ident["metrics"]["plots"]
    assert set(plots["models"]) == {"above", "below"}
    assert "plots" not in ident["result"]  # the parameter-set fragment stays lean
    edges = plots["sweep"]["edges"]
    assert edges["b_u_v"] == pytest.approx(ident["result"]["dead_zone"]["b_u_v"])
    for side in ("above", "below"):
        m = plots["models"][side]
        assert len(m["bode"]["fra"]["omega_rad_s"]) == 8
        assert m["validation"]["fit_pct"] == pytest.approx(ident["metrics"][side]["fit_pct"])
    design = wait(
        api, start(api, unit_id, "design", identification_run_id=ident["id"]).json()["id"]
    )
    assert design["status"] == "done", design["error"]
    for side in ("above", "below"):
        summary = design["metrics"][side]
        loop = summary["loop"]
        w = np.array(loop["omega_rad_s"])
        mag = np.array(loop["loop_db"])
        # the decimated |L| crosses 0 dB where the margins' root finder put the crossover
        i = int(np.flatnonzero((mag[:-1] > 0) & (mag[1:] <= 0))[0])
        assert (
            w[i] <= summary["crossover_rad_s"] * 1.02
            and w[i + 1] >= summary["crossover_rad_s"] / 1.02
        )
        assert max(loop["sensitivity_db"]) == pytest.approx(summary["peak_sensitivity_db"], abs=0.3)
        # the Nyquist curve is the same L: |re + j im| in dB is loop_db
        re, im = np.array(loop["loop_re"]), np.array(loop["loop_im"])
        np.testing.assert_allclose(20 * np.log10(np.hypot(re, im)), mag, atol=0.01)
    assert len(json.dumps(design["metrics"])) < 100_000
