"""The worker's command inbox: a receiver thread reads the pipe, the control thread never
blocks on it.

``Connection.recv`` on the control thread blocks until a whole message has arrived: a
command larger than the pipe's buffer (a long experiment signal) arrives in chunks at
the pace of the app's writer, which competes for the app's GIL under load. Here the
blocking reads (GIL released) happen on a receiver thread that only queues the raw
bytes; the control thread takes them without waiting and unpickles them itself (the app
caps a command at :data:`app.runtime.protocol.MAX_COMMAND_BYTES`, so that is bounded).
"""

from __future__ import annotations

import pickle
import queue
import threading
from multiprocessing.connection import Connection
from typing import Any

from app.runtime.protocol import MAX_COMMAND_BYTES

#: what :meth:`CommandInbox.get` returns when no command is waiting
EMPTY: Any = object()
_EOF = b""


class CommandInbox:
    """Commands from ``conn``, received by a daemon thread.

    Parameters
    ----------
    conn : the command end of the pipe (only this inbox reads it)
    max_bytes : larger messages are dropped and counted in ``dropped``
    """

    def __init__(self, conn: Connection, max_bytes: int = MAX_COMMAND_BYTES) -> None:
        self._conn = conn
        self.max_bytes = max_bytes
        self.dropped = 0
        self._q: queue.SimpleQueue[bytes] = queue.SimpleQueue()
        self._thread = threading.Thread(target=self._run, name="runtime-receiver", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        conn, put = self._conn, self._q.put
        while True:
            try:
                data = conn.recv_bytes()
            except (EOFError, OSError):
                put(_EOF)
                return
            if not data:
                continue
            if len(data) > self.max_bytes:
                self.dropped += 1  # the app refuses these before sending; never expected
                continue
            put(data)

    def get(self, timeout_s: float = 0.0) -> Any:
        """The next command (waits up to ``timeout_s``), or :data:`EMPTY`.

        Raises EOFError once the app's end is closed.
        """
        if timeout_s <= 0 and self._q.empty():
            return EMPTY  # the common case of every tick, without raising queue.Empty
        try:
            data = self._q.get(timeout=timeout_s) if timeout_s > 0 else self._q.get_nowait()
        except queue.Empty:
            return EMPTY
        if data == _EOF:
            self._q.put(_EOF)  # stays closed for later calls
            raise EOFError("the app closed the command pipe")
        try:
            return pickle.loads(data)
        except Exception:
            self.dropped += 1
            return None  # not a command tuple: the dispatcher ignores it
