"""Running a benchmark against an older revision's package in the same run (``--baseline REV``).

The revision's ``fgw_service`` is exported with ``git archive`` to a temporary folder and the
benchmark script (this tree's) is run again in a subprocess whose ``PYTHONPATH`` puts that
package first: the same measuring code, the old simulation code, the same machine and minute.
The scripts use only the package's public API, which the old revisions share.
"""

from __future__ import annotations

import atexit
import json
import os
import shutil
import subprocess
import sys
import tempfile
from functools import cache
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
#: set in the subprocess: the package tree the benchmark measures
TREE_ENV = "FGW_BENCHMARK_TREE"
#: the git repository the revisions come from (default: this checkout)
GIT_ENV = "FGW_BENCHMARK_GIT"


def use_tree() -> None:
    """Import ``fgw_service`` from the tree a baseline run names, else from this repository."""
    sys.path.insert(0, os.environ.get(TREE_ENV) or str(REPO))


@cache
def export(rev: str) -> Path:
    """``fgw_service`` (and ``configs``) as they were at ``rev``, in a temporary folder."""
    out = Path(tempfile.mkdtemp(prefix=f"fgw-baseline-{rev[:12]}-"))
    atexit.register(shutil.rmtree, out, True)
    archive = subprocess.run(
        ["git", "-C", os.environ.get(GIT_ENV, str(REPO)), "archive", rev, "fgw_service", "configs"],
        check=True,
        capture_output=True,
    ).stdout
    subprocess.run(["tar", "-x", "-C", str(out)], input=archive, check=True)
    return out


def run(rev: str, script: Path, *args: str) -> dict:
    """Run ``script args`` on ``rev``'s package; its last output line, as JSON."""
    env = {**os.environ, TREE_ENV: str(export(rev)), "PYTHONPATH": str(export(rev))}
    done = subprocess.run(
        [sys.executable, str(script), *args], env=env, capture_output=True, text=True, check=False
    )
    if done.returncode != 0:
        raise RuntimeError(f"{script.name} on {rev} failed:\n{done.stderr[-2000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])
