"""Password hashing, API token format and hashing, JWT issue/verify/expiry."""

from __future__ import annotations

from datetime import UTC, datetime, timedelta

import jwt
import pytest

from app import security

SECRET = "s" * 48


def test_passwords_hash_with_argon2id_and_verify() -> None:
    digest = security.hash_password("correct horse")
    assert digest.startswith("$argon2id$")
    assert "correct horse" not in digest
    assert security.verify_password("correct horse", digest)
    assert not security.verify_password("correct horsE", digest)
    assert not security.verify_password("x", "not-a-hash")
    assert security.hash_password("correct horse") != digest  # salted


def test_api_tokens_are_random_and_hash_to_sha256() -> None:
    a, b = security.new_api_token(), security.new_api_token()
    assert a != b and a.startswith(security.API_TOKEN_PREFIX) and len(a) == 3 + 43
    # FIPS 180-2 test vector for "abc".
    assert security.hash_api_token("abc") == (
        "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
    )


def test_jwt_round_trip_and_expiry() -> None:
    now = datetime.now(UTC)
    token = security.issue_jwt(7, "eve", "engineer", SECRET, ttl_s=60, now=now)
    claims = security.verify_jwt(token, SECRET)
    assert (claims.user_id, claims.name, claims.role) == (7, "eve", "engineer")
    assert claims.expires_at - claims.issued_at == timedelta(seconds=60)
    with pytest.raises(security.InvalidToken, match="expired"):
        security.verify_jwt(token, SECRET, now=now + timedelta(seconds=61))
    old = security.issue_jwt(7, "eve", "engineer", SECRET, ttl_s=60, now=now - timedelta(hours=1))
    with pytest.raises(security.InvalidToken, match="expired"):
        security.verify_jwt(old, SECRET)


def test_jwt_rejects_forgery() -> None:
    token = security.issue_jwt(1, "ada", "admin", SECRET)
    with pytest.raises(security.InvalidToken):
        security.verify_jwt(token, "t" * 48)
    forged = jwt.encode(
        {"sub": "1", "role": "admin", "iss": "throttlelab", "iat": 0, "exp": 4_000_000_000},
        "t" * 48,
        algorithm="HS256",
    )
    with pytest.raises(security.InvalidToken):
        security.verify_jwt(forged, SECRET)
    unsigned = jwt.encode(
        {"sub": "1", "iss": "throttlelab", "iat": 0, "exp": 4_000_000_000}, None, algorithm="none"
    )
    with pytest.raises(security.InvalidToken):
        security.verify_jwt(unsigned, SECRET)
    with pytest.raises(ValueError, match="secret"):
        security.issue_jwt(1, "ada", "admin", "short")


def test_secret_file_is_created_once(tmp_path: object, monkeypatch: pytest.MonkeyPatch) -> None:
    from pathlib import Path

    monkeypatch.delenv("THROTTLELAB_JWT_SECRET", raising=False)
    first = security.load_or_create_secret(Path(str(tmp_path)))
    assert len(first) >= 32 and security.load_or_create_secret(Path(str(tmp_path))) == first
    assert (Path(str(tmp_path)) / security.SECRET_FILE).stat().st_mode & 0o077 == 0
