"""``throttlelab user add/list`` against a temporary data directory."""

from __future__ import annotations

from pathlib import Path

import pytest

from app.cli import main
from app.store import open_store, sqlite_url, users


def test_user_add_with_password_then_authenticate(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code = main(
        [
            "user",
            "add",
            "ingrid",
            "--role",
            "engineer",
            "--password",
            "s3cret-pass",
            "--data-dir",
            str(tmp_path),
        ]
    )
    assert code == 0
    assert "created user ingrid" in capsys.readouterr().out
    store = open_store(sqlite_url(tmp_path))
    with store.session() as s:
        assert users.authenticate(s, "ingrid", "s3cret-pass").role == "engineer"
    store.dispose()


def test_user_add_generates_and_prints_a_password(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert (
        main(
            ["user", "add", "otto", "--role", "operator", "--generate", "--data-dir", str(tmp_path)]
        )
        == 0
    )
    out = capsys.readouterr().out
    password = out.split("password: ")[1].strip()
    store = open_store(sqlite_url(tmp_path))
    with store.session() as s:
        assert users.authenticate(s, "otto", password).role == "operator"
    store.dispose()
    assert main(["user", "list", "--data-dir", str(tmp_path)]) == 0
    assert "otto\toperator\tactive" in capsys.readouterr().out


def test_user_add_bad_input_exits_2_naming_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = ["--data-dir", str(tmp_path), "--role", "admin"]
    assert main(["user", "add", "root", "--password", "short", *args]) == 2
    assert "--password" in capsys.readouterr().err
    assert main(["user", "add", "root", "--password", "long-enough", *args]) == 0
    assert main(["user", "add", "root", "--password", "long-enough", *args]) == 2
    assert "already exists" in capsys.readouterr().err
