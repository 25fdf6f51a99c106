"""Campaign summary and spec: pass rates counted by hand, validation, CLI errors."""

from __future__ import annotations

from typing import Any

import pytest

from app.campaign import CampaignSpec, summarise
from app.cli import main
from core.metrics import ITEMS


def _record(unit: str, temp: float, fails: dict[tuple[str, float, float], list[str]]) -> dict:
    steps: list[dict[str, Any]] = []
    for group, a, b in (("above", 20, 22), ("below", 5, 8), ("through", 14, 20)):
        items = fails.get((group, a, b), [])
        steps.append(
            {
                "group": group,
                "from_deg": a,
                "to_deg": b,
                "passed": not items,
                "fails": [{"item": i, "value": 10.0, "limit": 5.0, "unit": "%"} for i in items],
            }
        )
    failed_items = {i for s in steps for f in s["fails"] for i in [f["item"]]}
    return {
        "unit": unit,
        "temperature_c": temp,
        "dead_zone_source": "truth",
        "passed_steps": sum(s["passed"] for s in steps),
        "total_steps": len(steps),
        "passed": all(s["passed"] for s in steps),
        "items": {i: i not in failed_items for i in ITEMS},
        "groups": {s["group"]: s["passed"] for s in steps},
        "steps": steps,
    }


def test_rates_and_worst_by_hand() -> None:
    records = [
        _record("u0", 20, {}),
        _record("u1", 20, {("below", 5, 8): ["overshoot_pct", "settling_ms"]}),
        _record("u2", -40, {("below", 5, 8): ["overshoot_pct"], ("through", 14, 20): ["delay_ms"]}),
        _record("u3", 120, {}),
    ]
    s = summarise(records)
    assert (s["pairs"], s["passed"], s["pass_rate"]) == (4, 2, 0.5)
    assert s["step_pass_rate"] == pytest.approx(9 / 12)
    assert s["by_item"]["overshoot_pct"]["pair_pass_rate"] == 0.5
    assert s["by_item"]["overshoot_pct"]["failed_steps"] == 2
    assert s["by_item"]["settling_ms"]["pair_pass_rate"] == 0.75
    assert s["by_item"]["ss_error_pct"]["pair_pass_rate"] == 1.0
    assert s["by_group"]["below"]["pair_pass_rate"] == 0.5
    assert s["by_group"]["through"]["pair_pass_rate"] == 0.75
    assert s["by_group"]["above"]["pair_pass_rate"] == 1.0
    assert [w["unit"] for w in s["worst"]] == ["u2", "u1"]  # fewest steps passed first
    assert "5→8 overshoot_pct 10/5%" in s["worst"][0]["fails"]
    assert s["by_temperature"] == {"-40": 0.0, "20": 0.5, "120": 1.0}
    with pytest.raises(ValueError):
        summarise([])


def test_spec_tasks_are_deterministic_and_distinct() -> None:
    a = CampaignSpec(units=3, temperatures_c=(-40.0, 20.0), seed=7).tasks()
    b = CampaignSpec(units=3, temperatures_c=(-40.0, 20.0), seed=7).tasks()
    assert a == b and len(a) == 6
    assert len({t.noise_seed for t in a}) == 6
    assert {(t.unit_index, t.temperature_c) for t in a} == {
        (i, t) for i in range(3) for t in (-40.0, 20.0)
    }
    with pytest.raises(ValueError, match="temperature"):
        CampaignSpec(units=1, temperatures_c=(150.0,))
    with pytest.raises(ValueError, match="units"):
        CampaignSpec(units=0)


@pytest.mark.parametrize(
    "argv, word",
    [
        (["--units", "0"], "--units"),
        (["--units", "2", "--temperatures", "cold"], "--temperatures"),
        (["--units", "2", "--temperatures", "20,200"], "200"),
        (["--units", "2", "--workers", "0"], "--workers"),
        (["--units", "2", "--controller", "pid"], "--controller"),
        (["--units", "2", "--out", "/nonexistent/dir/x.json"], "--out"),
    ],
)
def test_cli_bad_arguments(argv: list[str], word: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["campaign", *argv, "--json"]) == 2
    err = capsys.readouterr().err.strip()
    assert word in err and "\n" not in err
