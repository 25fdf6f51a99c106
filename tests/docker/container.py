"""Reading docker/Dockerfile, docker/compose.yaml and .dockerignore without a Docker engine."""

from __future__ import annotations

import fnmatch
import json
import shlex
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

ROOT = Path(__file__).resolve().parents[2]
DOCKERFILE = ROOT / "docker" / "Dockerfile"
COMPOSE = ROOT / "docker" / "compose.yaml"
DOCKERIGNORE = ROOT / ".dockerignore"


@dataclass(frozen=True)
class Instruction:
    stage: str  # name (or index) of the stage it belongs to
    keyword: str  # upper case
    text: str  # the arguments, continuation lines joined


@dataclass
class Dockerfile:
    instructions: list[Instruction] = field(default_factory=list)
    stages: list[str] = field(default_factory=list)

    def of(self, keyword: str, stage: str | None = None) -> list[Instruction]:
        return [
            i
            for i in self.instructions
            if i.keyword == keyword and (stage is None or i.stage == stage)
        ]


def parse_dockerfile(path: Path = DOCKERFILE) -> Dockerfile:
    """Instructions with their stage; comments dropped, ``\\`` continuations joined."""
    out = Dockerfile()
    logical: list[str] = []
    pending = ""
    for raw in path.read_text().splitlines():
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        if line.endswith("\\"):
            pending += line[:-1] + " "
            continue
        logical.append(pending + line)
        pending = ""
    assert not pending, "Dockerfile ends inside a continuation"
    stage = ""
    for line in logical:
        keyword, _, text = line.partition(" ")
        keyword = keyword.upper()
        text = text.strip()
        if keyword == "FROM":
            words = text.split()
            stage = (
                words[2] if len(words) == 3 and words[1].upper() == "AS" else str(len(out.stages))
            )
            out.stages.append(stage)
        out.instructions.append(Instruction(stage, keyword, text))
    return out


def exec_form(text: str) -> list[str]:
    """A JSON exec-form argument list (``["a", "b"]``)."""
    value = json.loads(text)
    assert isinstance(value, list) and all(isinstance(v, str) for v in value), text
    return value


def copy_arguments(text: str) -> tuple[dict[str, str], list[str], str]:
    """``COPY [--flag=v ...] src... dest`` → flags, sources, destination."""
    words = exec_form(text) if text.startswith("[") else shlex.split(text)
    flags = {}
    while words and words[0].startswith("--"):
        name, _, value = words.pop(0)[2:].partition("=")
        flags[name] = value
    return flags, words[:-1], words[-1]


def env_pairs(text: str) -> dict[str, str]:
    """``ENV A=1 B=2`` (the key=value form only)."""
    pairs = {}
    for word in shlex.split(text):
        key, sep, value = word.partition("=")
        assert sep, f"ENV {text!r}: use the key=value form"
        pairs[key] = value
    return pairs


def dockerfile_env(dockerfile: Dockerfile, stage: str) -> dict[str, str]:
    env: dict[str, str] = {}
    for i in dockerfile.of("ENV", stage):
        env.update(env_pairs(i.text))
    return env


def load_compose(path: Path = COMPOSE) -> dict[str, Any]:
    data = yaml.safe_load(path.read_text())
    assert isinstance(data, dict)
    return data


def compose_environment(service: dict[str, Any]) -> dict[str, str]:
    env = service.get("environment") or {}
    if isinstance(env, list):
        env = dict(item.split("=", 1) for item in env)
    return {str(k): str(v) for k, v in env.items()}


def dockerignore_patterns(path: Path = DOCKERIGNORE) -> list[str]:
    if not path.exists():
        return []
    lines = [line.strip() for line in path.read_text().splitlines()]
    return [line for line in lines if line and not line.startswith("#")]


def ignored(relative: str, patterns: list[str]) -> bool:
    """Whether the build context leaves ``relative`` (or a parent of it) out.

    Enough of the ``.dockerignore`` syntax for this project's file: ``**/`` prefixes,
    shell wildcards, later ``!`` exceptions.
    """
    parts = Path(relative).parts
    candidates = ["/".join(parts[: n + 1]) for n in range(len(parts))]
    result = False
    for pattern in patterns:
        negate = pattern.startswith("!")
        pat = pattern[1:] if negate else pattern
        pat = pat.strip("/")
        alternatives = [pat, pat[3:]] if pat.startswith("**/") else [pat]
        for candidate in candidates:
            names = [candidate] + (
                ["/".join(candidate.split("/")[k:]) for k in range(1, candidate.count("/") + 1)]
                if pat.startswith("**/")
                else []
            )
            if any(fnmatch.fnmatchcase(n, a) for n in names for a in alternatives):
                result = not negate
    return result
