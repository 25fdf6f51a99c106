"""The 3D view's cost beside the loop's lateness: one realtime simulated unit, viser off and on.

Runs one simulated unit in ``realtime`` pacing (open loop, the voltage switched between
``--high-v`` and 0 V every ``--switch-s``, so the plate keeps moving: the angle changes
the view renders on) and the app-side ring reader a WebSocket streamer would be. Then the
same with the app's 3D view (:func:`app.viz.start_view`: the viser server and its
telemetry feed thread) started in this process on ``--port`` with ``--clients`` viewer
connections (a WebSocket client each that receives and drops every scene message, as a
browser would before it draws). With ``--browser`` a headless Debian chromium opens the
view instead and draws it (software WebGL), and its CPU is counted as well.

Prints, for both phases, the loop's lateness p50/p99/max and overruns over the phase, the
CPU the app side (this process) and the browser used, and the ratios on/off; the 3D
view's CPU share is the app side's extra CPU (plus the browser's) per wall second. Then a
phase with the plate at rest (0 V: nothing new to draw; viser's client draws on demand,
so only its 1 s heartbeat frame remains) and, with ``--browser``, the same with viser's
default lighting (environment map, shadows) as the baseline of the same run: the
browser's CPU at rest, the view's lighting against the default.

    .venv/bin/python bench/view3d_cost.py [--duration-s 30] [--port 8621] [--browser]
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import os
import shutil
import subprocess
import tempfile
import threading
import time
from dataclasses import dataclass
from typing import Any

from app.runtime import DriverSpec, RuntimeCommandError, RuntimeConfig, UnitRuntime

UNIT_ID = 1
TICK_S = os.sysconf("SC_CLK_TCK")


def _cpu_s(pid: int) -> float:
    """User + system CPU time of a process and its reaped children so far [s]."""
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return sum(int(v) for v in fields[11:15]) / TICK_S


def _tree_cpu_s(root: int) -> float:
    """CPU time of ``root`` and every live descendant [s] (a browser's processes)."""
    children: dict[int, list[int]] = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as f:
                ppid = int(f.read().rsplit(")", 1)[1].split()[1])
        except (OSError, ValueError, IndexError):
            continue
        children.setdefault(ppid, []).append(int(entry))
    total, todo = 0.0, [root]
    while todo:
        pid = todo.pop()
        with contextlib.suppress(OSError):
            total += _cpu_s(pid)
        todo.extend(children.get(pid, []))
    return total


class OneUnit:
    """The :class:`app.viz.throttle3d.LiveSource` of one runtime (as RuntimeManager reads it)."""

    def __init__(self, rt: UnitRuntime) -> None:
        self.rt = rt

    def connected_ids(self) -> list[int]:
        return [UNIT_ID]

    def telemetry(
        self, unit_id: int, seq: int | None, decimation: int, max_records: int = 2000
    ) -> dict[str, Any]:
        reader = self.rt.reader()
        start = reader.head if seq is None else seq
        recs, next_seq, lost = reader.read_since(start, max_records)
        fields = list(recs.dtype.names or ())
        return {"next_seq": next_seq, "lost": lost, "fields": fields, "samples": recs.tolist()}


@dataclass
class Phase:
    label: str
    wall_s: float
    ticks: int
    p50_s: float
    p99_s: float
    max_s: float
    overruns: int
    app_cpu_s: float
    worker_cpu_s: float
    browser_cpu_s: float
    scene_messages: int
    faults: int

    def line(self) -> str:
        return (
            f"{self.label:>8}: {self.wall_s:.0f} s, {self.ticks} ticks; lateness p50 "
            f"{self.p50_s * 1e6:.0f} µs, p99 {self.p99_s * 1e6:.0f} µs, max(phase) "
            f"{self.max_s * 1e6:.0f} µs; overruns {self.overruns}, faults {self.faults}; "
            f"CPU per wall s: app side "
            f"{100 * self.app_cpu_s / self.wall_s:.1f} %, worker "
            f"{100 * self.worker_cpu_s / self.wall_s:.1f} %, browser "
            f"{100 * self.browser_cpu_s / self.wall_s:.1f} %; scene messages to viewers "
            f"{self.scene_messages}"
        )


def _viewer(port: int, stop: threading.Event, counter: list[int]) -> None:
    """A viewer connection that receives and drops every message of the view."""
    import viser
    import websockets
    from websockets.typing import Subprotocol

    # the browser client names its version in the subprotocol; viser refuses other versions
    protocol = Subprotocol(f"viser-v{viser.__version__}")

    async def run() -> None:
        url = f"ws://127.0.0.1:{port}"
        async with websockets.connect(url, subprotocols=[protocol], max_size=None) as ws:
            while not stop.is_set():
                try:
                    await asyncio.wait_for(ws.recv(), timeout=0.2)
                    counter[0] += 1
                except TimeoutError:
                    pass

    with contextlib.suppress(Exception):
        asyncio.run(run())


def _phase(
    rt: UnitRuntime, label: str, duration_s: float, high_v: float, switch_s: float,
    browser: subprocess.Popen[bytes] | None, counter: list[int],
) -> Phase:  # fmt: skip
    if rt.health().faults:  # latched before the phase (e.g. while a browser started)
        _recover(rt)
    reader = rt.reader()
    before = rt.health()
    worker_pid = before.pid
    seq = reader.head
    app0, worker0 = _cpu_s(os.getpid()), _cpu_s(worker_pid)
    browser0 = _tree_cpu_s(browser.pid) if browser else 0.0
    messages0 = counter[0]
    t0 = time.monotonic()
    next_switch, high = t0, False
    faults = 0
    while (now := time.monotonic()) < t0 + duration_s:
        if rt.health().faults:  # a latched fault (an overrun) stops the motor: count, go on
            faults += 1
            _recover(rt)
        if now >= next_switch:  # the plate opens, then the springs pull it back
            high = not high
            try:
                rt.set_voltage(high_v if high else 0.0)
            except RuntimeCommandError:  # latched since the check above
                faults += 1
                _recover(rt)
            next_switch += switch_s
        time.sleep(0.05)  # the app side reads the ring at ~20 Hz, as a streamer does
        _, seq, _ = reader.read_since(seq)
    wall = time.monotonic() - t0
    after = rt.health()
    p50, p99, n = after.since(before)
    return Phase(
        label=label,
        wall_s=wall,
        ticks=n,
        p50_s=p50,
        p99_s=p99,
        max_s=_phase_max(after.lateness_hist - before.lateness_hist),
        overruns=after.overruns - before.overruns,
        app_cpu_s=_cpu_s(os.getpid()) - app0,
        worker_cpu_s=_cpu_s(worker_pid) - worker0,
        browser_cpu_s=(_tree_cpu_s(browser.pid) - browser0) if browser else 0.0,
        scene_messages=counter[0] - messages0,
        faults=faults,
    )


def _recover(rt: UnitRuntime) -> None:
    """Reset a latched fault (this machine's stalls trip the loop now and then) and go on."""
    rt.reset_fault()
    rt.set_mode("voltage")


def _phase_max(hist: Any) -> float:
    """The upper edge of the highest non-empty 1 µs bin of a phase's lateness histogram [s]
    (the last bin holds everything from 10 ms)."""
    import numpy as np

    nz = np.nonzero(hist)[0]
    return float(nz[-1] + 1) * 1e-6 if len(nz) else float("nan")


def _ratio(a: float, b: float) -> str:
    return f"{a / b:.2f}" if b > 0 else "n/a"


def _per_s(cpu_s: float, phase: Phase) -> str:
    return f"{100 * cpu_s / phase.wall_s:.1f} %"


def _compare(on: Phase, off: Phase, browser: bool) -> None:
    """The loop's lateness and the CPU with the view on against off."""
    extra = (on.app_cpu_s / on.wall_s - off.app_cpu_s / off.wall_s) + on.browser_cpu_s / on.wall_s
    print(
        f"  ratio on/off: lateness p50 {_ratio(on.p50_s, off.p50_s)}, "
        f"p99 {_ratio(on.p99_s, off.p99_s)}, max {_ratio(on.max_s, off.max_s)}; "
        f"overruns {off.overruns} → {on.overruns}"
    )
    print(
        f"  3D view CPU share: {100 * extra:.1f} % of one core "
        f"({os.cpu_count()} CPUs here); app side on/off "
        f"{_ratio(on.app_cpu_s / on.wall_s, off.app_cpu_s / off.wall_s)}; "
        f"{on.scene_messages / on.wall_s:.1f} scene messages/s"
        + ("" if browser else " to each viewer (no drawing: add --browser)")
    )


def _viser_default_lighting(scene: Any) -> None:
    """What a viser scene lights with unless told otherwise: the baseline of the same run."""
    scene.configure_environment_map()
    scene.configure_default_lights(enabled=True, cast_shadow=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--duration-s", type=float, default=30.0, help="each phase [s]")
    ap.add_argument("--port", type=int, default=8621, help="the 3D view's port")
    ap.add_argument("--clients", type=int, default=1, help="viewer connections (no --browser)")
    ap.add_argument("--browser", action="store_true", help="a headless chromium draws the view")
    ap.add_argument("--high-v", type=float, default=1.6, help="the opening voltage [V]")
    ap.add_argument("--switch-s", type=float, default=0.25, help="voltage switch period [s]")
    args = ap.parse_args()

    from app.viz import start_view

    rt = UnitRuntime(RuntimeConfig(driver=DriverSpec("simulated", {"seed": 0}), pacing="realtime"))
    rt.start()
    print(f"worker: {rt.ready_info.get('line', '')}")
    counter = [0]
    stop = threading.Event()
    threads: list[threading.Thread] = []
    browser: subprocess.Popen[bytes] | None = None
    profile = tempfile.mkdtemp(prefix="view3d-cost-")
    view = None
    try:
        rt.set_voltage(0.0)
        rt.set_mode("voltage")
        time.sleep(0.5)  # past the start-up
        off = _phase(rt, "3D off", args.duration_s, args.high_v, args.switch_s, None, counter)
        print(off.line())

        view = start_view("127.0.0.1", args.port, OneUnit(rt))
        if not view.enabled:
            raise SystemExit(f"the 3D view did not start: {view.reason}")
        if args.browser:
            exe = shutil.which("chromium") or "/usr/bin/chromium"
            browser = subprocess.Popen(
                [exe, "--headless=new", "--no-sandbox", "--use-angle=swiftshader",
                 "--enable-unsafe-swiftshader", f"--user-data-dir={profile}",
                 "--window-size=1024,768", f"http://127.0.0.1:{args.port}/"],
                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            )  # fmt: skip
            time.sleep(5.0)  # the page loads and connects
        else:
            for _ in range(args.clients):
                th = threading.Thread(target=_viewer, args=(args.port, stop, counter), daemon=True)
                th.start()
                threads.append(th)
            time.sleep(1.0)  # connected; the initial scene sent
        label = "3D on" + (" (browser)" if browser else f" ({args.clients} viewer)")
        on = _phase(rt, label, args.duration_s, args.high_v, args.switch_s, browser, counter)
        print(on.line())
        _compare(on, off, browser is not None)
        still = _phase(rt, "still", args.duration_s, 0.0, args.switch_s, browser, counter)
        print(still.line() + "  (plate at rest: nothing new to draw)")
        if browser is not None:
            _viser_default_lighting(view.server.scene)
            time.sleep(2.0)  # the environment map reaches the browser
            default = _phase(
                rt, "default lighting, still", args.duration_s, 0.0, args.switch_s, browser, counter
            )
            print(default.line())
            print(
                f"  browser CPU at rest: {_per_s(still.browser_cpu_s, still)} with the view's "
                f"lighting, {_per_s(default.browser_cpu_s, default)} with viser's default "
                f"(environment map and shadows): ratio "
                f"{_ratio(still.browser_cpu_s / still.wall_s, default.browser_cpu_s / default.wall_s)}"  # noqa: E501
                f"; moving {_per_s(on.browser_cpu_s, on)}"
            )
    finally:
        stop.set()
        if browser is not None:
            browser.terminate()
            with contextlib.suppress(Exception):
                browser.wait(10)
        for th in threads:
            th.join(2)
        if view is not None:
            view.stop()
        rt.close()
        shutil.rmtree(profile, ignore_errors=True)


if __name__ == "__main__":
    main()
