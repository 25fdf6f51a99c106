"""The dashboard's role table (frontend/src/lib/roles.ts, which greys out controls) must
say what the backend's permission table enforces, or the page offers what the API refuses
(or hides what it allows)."""

import re
from pathlib import Path

from app.store.models import ROLES
from app.store.permissions import PERMISSIONS

ROLES_TS = Path(__file__).resolve().parents[2] / "frontend" / "src" / "lib" / "roles.ts"


def _frontend_table() -> tuple[dict[str, str], list[str]]:
    text = ROLES_TS.read_text(encoding="utf-8")
    block = re.search(r"export const NEEDS = \{(.*?)\}", text, re.S)
    assert block, "NEEDS table not found in roles.ts"
    needs = dict(re.findall(r'"?([\w.]+)"?\s*:\s*"(\w+)"', block.group(1)))
    rank = re.search(r"const RANK[^=]*=\s*\{(.*?)\}", text, re.S)
    assert rank, "RANK table not found in roles.ts"
    order = sorted(re.findall(r"(\w+)\s*:\s*(\d+)", rank.group(1)), key=lambda kv: int(kv[1]))
    return needs, [name for name, _ in order]


def test_the_frontend_role_table_matches_the_backend_permissions():
    needs, order = _frontend_table()
    assert needs == PERMISSIONS
    assert order == list(ROLES)
