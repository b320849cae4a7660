"""Atomically written results honour the umask, as a plain ``open()`` would (issue 13, item 3):
a daemon running as another account must be able to read a trained policy or a figure."""

from __future__ import annotations

import os
import stat
from pathlib import Path

import matplotlib.pyplot as plt
import pytest

from fgw_service.atomic import atomic_save, atomic_write_text, current_umask
from fgw_service.report.figures import save_figure
from fgw_service.service.report import write_json


@pytest.fixture(params=[0o022, 0o027, 0o077])
def umask(request):
    old = os.umask(request.param)
    try:
        yield request.param
    finally:
        os.umask(old)


def _mode(path: Path) -> int:
    return stat.S_IMODE(path.stat().st_mode)


def test_current_umask_reads_without_changing(umask):
    assert current_umask() == umask
    assert current_umask() == umask


def test_text_figure_json_and_saved_model_get_open_s_permissions(tmp_path, umask):
    expected = 0o666 & ~umask
    plain = tmp_path / "plain.txt"
    plain.write_text("x")
    assert _mode(plain) == expected  # what open() gives, the reference

    text = atomic_write_text(tmp_path / "out" / "summary.json", "{}\n")
    assert _mode(text) == expected and text.read_text() == "{}\n"

    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    png = save_figure(fig, tmp_path / "fig.png")
    assert _mode(png) == expected and png.read_bytes()[:4] == b"\x89PNG"

    write_json(tmp_path / "metrics.json", {"a": 1})
    assert _mode(tmp_path / "metrics.json") == expected

    model = atomic_save(lambda tmp: Path(tmp).write_bytes(b"zip"), tmp_path / "model.zip")
    assert _mode(model) == expected
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


def test_failed_write_keeps_the_old_file_and_leaves_no_temporary(tmp_path):
    target = atomic_write_text(tmp_path / "model.zip", "old")

    def broken(tmp: str) -> None:
        Path(tmp).write_text("half")
        raise RuntimeError("interrupted")

    with pytest.raises(RuntimeError):
        atomic_save(broken, target)
    assert target.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["model.zip"]
