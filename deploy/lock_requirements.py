"""Print exact pins of what the dashboard needs, read from the installed environment.

    .venv/bin/python deploy/lock_requirements.py > /tmp/pins && review, then replace the pins
    in deploy/requirements-lock.txt (keep its header).

The roots are vis_core's runtime dependencies and the `app` extra of pyproject.toml; every
dependency of theirs whose environment marker holds on this interpreter is followed. Test
tools (the `test` extra) are left out: they do not run in the image.
"""

from __future__ import annotations

import importlib.metadata as metadata
import sys
import tomllib
from pathlib import Path

from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

PYPROJECT = Path(__file__).resolve().parents[1] / "pyproject.toml"


def root_requirements(pyproject: Path = PYPROJECT) -> list[Requirement]:
    """vis_core's dependencies and the `app` extra, as declared in pyproject.toml."""
    project = tomllib.loads(pyproject.read_text(encoding="utf-8"))["project"]
    declared = project["dependencies"] + project["optional-dependencies"]["app"]
    return [Requirement(line) for line in declared]


def closure(roots: list[Requirement]) -> dict[str, tuple[str, str]]:
    """canonical name -> (distribution name, installed version) for roots and their deps."""
    found: dict[str, tuple[str, str]] = {}
    todo = [req.name for req in roots]
    while todo:
        name = todo.pop()
        key = canonicalize_name(name)
        if key in found:
            continue
        dist = metadata.distribution(name)
        found[key] = (dist.metadata["Name"], dist.version)
        for line in dist.requires or []:
            req = Requirement(line)
            if req.marker is None or req.marker.evaluate({"extra": ""}):
                todo.append(req.name)
    return found


def main() -> int:
    for _key, (name, version) in sorted(closure(root_requirements()).items()):
        print(f"{name}=={version}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
