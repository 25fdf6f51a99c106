"""A process that proposes and approves parameter sets in a loop, for the crash tests.

``python -m tests.reliability.store_worker URL ACK_FILE PROPOSER_ID APPROVER_ID`` opens the
store at URL and, forever: creates a proposed set (by the proposer) with fresh content,
approves it (by the approver), and only after the approval's transaction has committed
appends ``set_id content_hash version`` to ACK_FILE (flushed and fsynced) — the same
moment a web request would get its 2xx. The parent kills it with SIGKILL at random.
"""

from __future__ import annotations

import os
import sys

from app.store import Actor, open_store, paramsets, users
from tests.app.store.sample import sample_content


def main(argv: list[str]) -> int:
    url, ack_path, proposer_id, approver_id = argv[0], argv[1], int(argv[2]), int(argv[3])
    store = open_store(url, migrate=False)
    with store.session() as session:
        proposer = Actor.of(users.get_user(session, proposer_id))
        approver = Actor.of(users.get_user(session, approver_id))
    unit_id = int(argv[4]) if len(argv) > 4 else 1
    fd = os.open(ack_path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    os.write(fd, b"ready\n")
    k = 0
    while True:
        k += 1
        content = sample_content()
        content["dead_zone"]["b_u_v"] = 1.0 + (os.getpid() % 997) * 1e-4 + k * 1e-7
        with store.transaction() as session:
            ps = paramsets.create_proposed(session, proposer, unit_id, content, comment=f"k{k}")
            set_id, etag = ps.id, ps.etag
        with store.transaction() as session:
            ps = paramsets.approve(session, approver, set_id, expected_etag=etag, comment="ok")
            line = f"{ps.id} {ps.content_hash} {ps.version}\n"
        os.write(fd, line.encode())  # acknowledged only after the commit returned
        os.fsync(fd)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
