"""Realtime units on a station: worker groups, one per CPU it may own, each up to
``units_per_core`` units (409 naming the capacity beyond), and a stalled worker reported
at once from its header, with the watchdog's motor-off."""

from __future__ import annotations

import os
import signal
import time

import pytest

from app.runtime import GroupConfig, RuntimeConfig
from app.runtime import layout as L
from app.services import runtime as runtime_service
from app.services.runtime import CapacityExceeded, RuntimeManager, realtime_cpus
from tests.app.api.conftest import Api, register_unit


def test_realtime_cpus_leave_one_to_the_app() -> None:
    cpus = realtime_cpus()
    allowed = os.sched_getaffinity(0)
    assert cpus and set(cpus) <= allowed
    assert len(cpus) == max(1, len(allowed) - 1)


def test_connects_beyond_the_cpus_are_refused_naming_the_capacity(api: Api) -> None:
    live = api.app.state.ctx.live
    live.cpus = [min(os.sched_getaffinity(0))]  # a one-CPU station
    live.units_per_core = 1  # its group takes one unit
    first, second = register_unit(api, "ETB-A"), register_unit(api, "ETB-B")
    post = api.client.post
    assert post(f"/api/units/{first}/connect", headers=api.eng).status_code == 200
    try:
        assert live.runtime(first).config.cpu == live.cpus[0]
        refused = post(f"/api/units/{second}/connect", headers=api.eng)
        assert refused.status_code == 409, refused.text
        assert "at most 1 realtime unit" in refused.json()["detail"]
        assert second not in live.connected_ids()
        status = api.client.get(f"/api/units/{second}/status", headers=api.eng).json()
        assert status["connected"] is False
    finally:
        assert post(f"/api/units/{first}/disconnect", headers=api.eng).status_code == 200
    # the CPU is free again
    assert post(f"/api/units/{second}/connect", headers=api.eng).status_code == 200
    post(f"/api/units/{second}/disconnect", headers=api.eng)


def test_two_realtime_workers_never_share_a_cpu(api: Api) -> None:
    live = api.app.state.ctx.live
    live.cpus = [0, 1]  # pinning is checked on the configuration; the OS may refuse it
    live.units_per_core = 1  # a full group: the next unit's group is on the next CPU
    units = [register_unit(api, f"ETB-{i}") for i in range(2)]
    try:
        for unit_id in units:
            answer = api.client.post(f"/api/units/{unit_id}/connect", headers=api.eng)
            assert answer.status_code == 200, answer.text
        assert {live.runtime(u).config.cpu for u in units} == {0, 1}
    finally:
        for unit_id in units:
            api.client.post(f"/api/units/{unit_id}/disconnect", headers=api.eng)


class FakeGroup:
    """Stands in for a WorkerGroup (no process): its CPU, capacity, and whether it runs."""

    def __init__(self, settings: GroupConfig, *, name: str) -> None:
        self.settings = settings
        self.name = name
        self.alive = True

    @property
    def cpu(self) -> int | None:
        return self.settings.cpu

    @property
    def capacity(self) -> int:
        return self.settings.capacity

    def is_alive(self) -> bool:
        return self.alive

    def close(self) -> None:
        self.alive = False


class FakeRuntime:
    """Stands in for a UnitRuntime hosted by a group (no process)."""

    def __init__(self, config: RuntimeConfig, *, name: str, group: FakeGroup) -> None:
        self.config = config
        self.name = name
        self.group = group
        self.alive = False

    def start(self) -> None:
        self.alive = True

    def is_alive(self) -> bool:
        return self.alive and self.group.is_alive()

    def close(self) -> None:
        self.alive = False


def test_units_fill_a_group_then_the_next_cpu_then_a_409_names_the_capacity(
    api: Api, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(runtime_service, "WorkerGroup", FakeGroup)
    monkeypatch.setattr(runtime_service, "UnitRuntime", FakeRuntime)
    monkeypatch.setattr(RuntimeManager, "status", lambda self, unit_id: unit_id)
    live = RuntimeManager(api.app.state.ctx.store, "realtime", cpus=[3, 2], units_per_core=2)
    ids = [register_unit(api, f"ETB-P{i}") for i in range(6)]

    def group_of(unit_id: int) -> FakeGroup:
        return live.runtime(unit_id).group  # type: ignore[attr-defined,no-any-return]

    for unit_id in ids[:4]:
        live.connect(unit_id)
    assert live.placement() == {3: ids[:2], 2: ids[2:4]}
    assert group_of(ids[0]) is group_of(ids[1]) and group_of(ids[0]).cpu == 3
    assert group_of(ids[2]) is group_of(ids[3]) and group_of(ids[2]).cpu == 2
    assert group_of(ids[0]).capacity == 2
    with pytest.raises(CapacityExceeded) as refused:
        live.connect(ids[4])
    message = str(refused.value)
    assert "at most 4 realtime unit(s): 2 per core on the 2 CPU(s)" in message
    assert "CPUs [2, 3]" in message
    assert ids[4] not in live.connected_ids()
    # a unit that leaves makes room in its group (the others stay where they are)
    first_group = group_of(ids[1])
    live.disconnect(ids[0])
    live.connect(ids[4])
    assert group_of(ids[4]) is first_group and live.placement()[3] == [ids[1], ids[4]]
    # a group whose last unit leaves stops, and its CPU takes a new group
    second_group = group_of(ids[2])
    live.disconnect(ids[2])
    live.disconnect(ids[3])
    assert not second_group.is_alive()
    live.connect(ids[5])
    assert group_of(ids[5]).cpu == 2 and group_of(ids[5]) is not second_group
    # a crashed group counts as free (its units are gone with it), after the room in
    # the groups that run
    first_group.alive = False
    live.connect(ids[0])
    assert group_of(ids[0]) is group_of(ids[5])
    live.connect(ids[1])
    assert group_of(ids[1]).cpu == 3 and group_of(ids[1]) is not first_group
    live.close_all()


def test_a_stalled_worker_is_reported_at_once_and_a_reset_cannot_release_it(api: Api) -> None:
    unit_id = register_unit(api)
    base = f"/api/units/{unit_id}"
    post = api.client.post
    assert post(f"{base}/connect", headers=api.eng).status_code == 200
    runtime = api.app.state.ctx.live.runtime(unit_id)
    assert post(f"{base}/voltage", json={"voltage_v": 1.0}, headers=api.eng).status_code == 200
    pid = runtime.pid
    assert pid is not None
    os.kill(pid, signal.SIGSTOP)
    try:
        deadline = time.monotonic() + 5
        while runtime.watchdog_trip is None and time.monotonic() < deadline:
            time.sleep(0.01)
        assert runtime.watchdog_trip is not None
        started = time.monotonic()
        status = api.client.get(f"{base}/status", headers=api.eng).json()
        assert time.monotonic() - started < 3.0
        assert status["responding"] is False
        assert status["mode"] == "off" and "WATCHDOG" in status["faults"]
        assert "forced the motor off" in status["fault_message"]
        # a reset the stalled worker never answers is a 503 and leaves the motor forced off
        runtime.reset_fault = lambda: type(runtime).reset_fault(runtime, timeout_s=0.5)  # type: ignore[method-assign]
        answer = post(f"{base}/reset-fault", headers=api.eng)
        assert answer.status_code == 503, answer.text
        assert runtime.segment.header[L.H_FORCE_DISABLE] == 1
    finally:
        os.kill(pid, signal.SIGCONT)
    # resumed, the loop sees the force word (the late reset is refused, not applied)
    deadline = time.monotonic() + 5
    while time.monotonic() < deadline:
        status = api.client.get(f"{base}/status", headers=api.eng).json()
        if status["responding"] and "WATCHDOG" in status["faults"]:
            break
        time.sleep(0.05)
    assert status["responding"] and status["mode"] == "off" and "WATCHDOG" in status["faults"]
    assert post(f"{base}/disconnect", headers=api.eng).status_code == 200
