"""Run ``throttlelab serve`` as a real process on a free loopback port, for tests."""

from __future__ import annotations

import queue
import signal
import socket
import subprocess
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import httpx


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind(("127.0.0.1", 0))
        port: int = sock.getsockname()[1]
        return port


def _reader(stream: object, lines: queue.Queue[str]) -> None:
    for line in iter(stream.readline, ""):  # type: ignore[attr-defined]
        lines.put(line)


@contextmanager
def serving(
    command: list[str], *, port: int, cwd: Path, env: dict[str, str], wait_s: float = 60.0
) -> Iterator[tuple[str, list[str]]]:
    """Start ``command`` (which must listen on ``port``), wait for ``/healthz``, yield the
    base URL and the output lines so far (the list keeps growing); on exit stop it with
    SIGINT and check it exited with 0."""
    server = subprocess.Popen(
        command, cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
    )
    lines: queue.Queue[str] = queue.Queue()
    threading.Thread(target=_reader, args=(server.stdout, lines), daemon=True).start()
    output: list[str] = []
    base = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + wait_s
        healthy = False
        while time.monotonic() < deadline and not healthy:
            assert server.poll() is None, "server exited:\n" + "".join(output)
            try:
                while True:
                    output.append(lines.get_nowait())
            except queue.Empty:
                pass
            try:
                healthy = httpx.get(f"{base}/healthz", timeout=1).status_code == 200
            except httpx.TransportError:
                time.sleep(0.2)
        assert healthy, f"no /healthz within {wait_s:g} s:\n" + "".join(output)
        yield base, output
    finally:
        server.send_signal(signal.SIGINT)
        try:
            server.wait(timeout=20)
        except subprocess.TimeoutExpired:
            server.kill()
            server.wait()
    assert server.returncode == 0, "".join(output)
