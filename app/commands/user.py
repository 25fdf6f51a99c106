"""``throttlelab user``: manage accounts in the store.

    throttlelab user add NAME --role engineer [--password PW | prompted | --generate]
    throttlelab user list

The database is ``--database-url``, else ``THROTTLELAB_DATABASE_URL``, else the SQLite file
in ``--data-dir`` (default ``THROTTLELAB_DATA_DIR`` or ``./data``). Without ``--password``
the password is prompted for on a terminal, and generated and printed otherwise (or with
``--generate``).
"""

from __future__ import annotations

import argparse
import getpass
import sys
from typing import Any

from app import security
from app.store import SYSTEM, StoreError, database_url, open_store, users
from app.store.models import ROLES


def _store(args: argparse.Namespace) -> Any:
    return open_store(args.database_url or database_url(args.data_dir))


def _password(args: argparse.Namespace) -> tuple[str, bool]:
    if args.password is not None:
        return args.password, False
    if not args.generate and sys.stdin.isatty():
        first = getpass.getpass(f"password for {args.name}: ")
        if first != getpass.getpass("again: "):
            raise ValueError("--password: the two entries differ")
        return first, False
    return security.generate_password(), True


def _add(args: argparse.Namespace) -> int:
    password, generated = _password(args)
    store = _store(args)
    try:
        with store.transaction() as session:
            user = users.create_user(session, SYSTEM, args.name, args.role, password)
            line = f"created user {user.name} (id {user.id}, role {user.role})"
    except StoreError as exc:
        field = getattr(exc, "field", None)
        raise ValueError(f"{'--' + field if field and field != 'name' else 'NAME'}: {exc}") from exc
    finally:
        store.dispose()
    print(line)
    if generated:
        print(f"password: {password}")
    return 0


def _list(args: argparse.Namespace) -> int:
    store = _store(args)
    try:
        with store.session() as session:
            for user in users.list_users(session):
                state = "active" if user.active else "inactive"
                print(f"{user.id}\t{user.name}\t{user.role}\t{state}")
    finally:
        store.dispose()
    return 0


def register(subparsers: Any) -> None:
    """Add the ``user`` command group."""
    parser = subparsers.add_parser("user", help="manage user accounts")
    sub = parser.add_subparsers(dest="user_command", required=True, metavar="ACTION")
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--database-url", help="SQLAlchemy URL (default: env or data dir)")
    common.add_argument("--data-dir", help="data directory holding throttlelab.db")

    add = sub.add_parser("add", parents=[common], help="create a user")
    add.add_argument("name", metavar="NAME")
    add.add_argument("--role", required=True, choices=ROLES)
    secret = add.add_mutually_exclusive_group()
    secret.add_argument("--password", help="the password (else prompted, or generated)")
    secret.add_argument("--generate", action="store_true", help="generate and print one")
    add.set_defaults(func=_add)

    show = sub.add_parser("list", parents=[common], help="list users")
    show.set_defaults(func=_list)
