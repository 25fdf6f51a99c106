"""Fixtures: a lockstep runtime on the nominal simulated unit with a P-law double."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from app.runtime import DriverSpec, LawSpec, RuntimeConfig, UnitRuntime

P_LAW = LawSpec("tests.app.runtime.laws:make_p_law", {"kp_v_per_deg": 0.05, "bias_v": 1.1})


def lockstep_config(seed: int = 3, **kwargs: object) -> RuntimeConfig:
    options: dict[str, object] = {"law": P_LAW, "ring_capacity": 1 << 14}
    options.update(kwargs)
    return RuntimeConfig(
        driver=DriverSpec("simulated", {"unit": "nominal", "seed": seed}),
        pacing="lockstep",
        **options,  # type: ignore[arg-type]
    )


@pytest.fixture
def runtime() -> Iterator[UnitRuntime]:
    rt = UnitRuntime(lockstep_config(), name="test")
    rt.start()
    try:
        yield rt
    finally:
        rt.close()
