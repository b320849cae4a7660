"""The README's set-up and test commands are exactly what CI runs."""

from __future__ import annotations

import re

from tests.conftest import REPO


def _readme_command(heading: str) -> str:
    text = (REPO / "README.md").read_text(encoding="utf-8")
    section = re.search(rf"^## {heading}\n(.*?)(?=^## )", text, re.S | re.M)
    assert section, f"README has no '## {heading}' section"
    block = re.search(r"```(?:sh|bash)\n(.*?)```", section.group(1), re.S)
    assert block, f"README's '{heading}' section has no shell block"
    lines = [ln for ln in block.group(1).splitlines() if ln.strip() and not ln.startswith("#")]
    assert len(lines) == 1, f"README's '{heading}' should be one command, got {lines}"
    return lines[0].strip()


def test_ci_runs_the_readme_commands() -> None:
    ci = (REPO / ".ci" / "run").read_text(encoding="utf-8").splitlines()
    for heading in ("Set up", "Test"):
        assert _readme_command(heading) in ci, f"README '{heading}' command is not in .ci/run"


def test_setup_pins_cpu_torch() -> None:
    assert "-c constraints.txt" in _readme_command("Set up")
    pins = (REPO / "constraints.txt").read_text(encoding="utf-8")
    assert re.search(r"^torch==\d+\.\d+\.\d+$", pins, re.M)


def _requirement_closure(root: str, extras: set[str]) -> set[str]:
    """Every distribution ``root[extras]`` pulls in, read from the installed metadata."""
    import importlib.metadata as md

    from packaging.requirements import Requirement
    from packaging.utils import canonicalize_name

    seen: set[str] = set()
    todo = [(root, extras)]
    while todo:
        name, wanted = todo.pop()
        key = canonicalize_name(name)
        if key in seen:
            continue
        seen.add(key)
        try:
            requires = md.distribution(name).requires or []
        except md.PackageNotFoundError:
            continue
        for text in requires:
            req = Requirement(text)
            if req.marker is None or any(req.marker.evaluate({"extra": e}) for e in wanted or {""}):
                todo.append((req.name, set(req.extras)))
    seen.discard(canonicalize_name(root))
    return seen


def test_readme_says_the_setup_needs_a_package_index_and_how_much_it_fetches() -> None:
    text = (REPO / "README.md").read_text(encoding="utf-8")
    section = re.search(r"^## Set up\n(.*?)(?=^## )", text, re.S | re.M).group(1)
    words = " ".join(section.split())
    assert "about fifty packages" in words and "package index" in words
    assert "--no-index --find-links" in words  # and what to do without one
    pulled = _requirement_closure("fgw-service", {"dev"})
    assert 35 <= len(pulled) <= 70, f"the set-up installs {len(pulled)} packages, not ~fifty"
