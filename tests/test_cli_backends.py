"""The ``--workers``/``--ray`` flags as every jobs command shares them: refused in one line where
they do not apply, and a run whose jobs fail ends in one line naming each, exit status 1."""

from __future__ import annotations

from fgw_service.cli import main
from tests.conftest import CONFIGS


def test_backend_flags_where_they_do_not_apply_are_one_line_errors(tmp_path, capsys) -> None:
    cfg = str(CONFIGS / "asymmetric.yaml")
    out = str(tmp_path / "out")
    for argv, flag in (
        (["evaluate", cfg, "--workers", "2", "--out", out], "--workers:"),
        (["train", cfg, "--ray", "--out", out], "--ray:"),
        (["sweep", str(CONFIGS / "sweep.yaml"), "--workers", "2", "--ray", "--out", out],
         "--workers:"),
    ):
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and flag in err, err


def test_a_suite_whose_job_fails_names_it_and_exits_1(tmp_path, monkeypatch, capsys) -> None:
    from fgw_service.policy import suite as suite_module

    suite = tmp_path / "suite"
    suite.mkdir()
    for name in ("alpha", "beta"):
        (suite / f"{name}.yaml").write_text((CONFIGS / "asymmetric.yaml").read_text())

    def fake(path, *_args):
        raise RuntimeError(f"the oracle ran out of memory on {path}")

    monkeypatch.setattr(suite_module, "evaluate_scenario_file", fake)
    assert main(["evaluate", "--suite", str(suite), "--quiet", "--out", str(tmp_path / "o")]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "2 of 2 jobs failed" in err
    assert "alpha: RuntimeError" in err and "beta: RuntimeError" in err
