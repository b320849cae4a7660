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
