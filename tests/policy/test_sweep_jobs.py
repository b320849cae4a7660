"""``fgw-service sweep --workers N``: one job per link, the same table and files as inline."""

from __future__ import annotations

import pytest

from fgw_service.cli import main
from fgw_service.jobs import ProcessBackend
from fgw_service.policy.sweep import run_sweep, sweep_links
from tests.conftest import CONFIGS
from tests.policy.conftest import scenario


@pytest.mark.timeout(180)
def test_a_sweep_on_a_process_pool_matches_the_inline_one(tmp_path) -> None:
    s = scenario("sweep")
    inline = run_sweep(s, tmp_path / "inline", seed=3)
    pooled = run_sweep(s, tmp_path / "pooled", seed=3, backend=ProcessBackend(2))
    assert pooled["rows"] == inline["rows"] and len(inline["rows"]) == 39
    for name in ("sweep.csv", "sweep.json"):
        pooled_file, inline_file = tmp_path / "pooled" / name, tmp_path / "inline" / name
        assert pooled_file.read_bytes() == inline_file.read_bytes()
    # a link swept alone gives the figures it gives beside the other
    alone = sweep_links(s, 3, [1])[0]
    both = sweep_links(s, 3, [0, 1])[1]
    # (the FAP link starts 1,379 m out, where a link can die until about 780 m: issue 18)
    assert alone == both and max(r["fap_throughput_mbps"] for r in alone) > 0
    # another seed, other figures (the seed reaches the links)
    assert run_sweep(s, tmp_path / "other", seed=4)["rows"] != inline["rows"]


def test_sweep_takes_the_backend_flags(tmp_path, capsys) -> None:
    cfg = str(CONFIGS / "sweep.yaml")
    out = tmp_path / "sweep"
    assert main(["sweep", cfg, "--out", str(out), "--workers", "2"]) == 0
    err = capsys.readouterr().err
    assert "2/2" in err and "links" in err
    with pytest.raises(SystemExit) as info:
        main(["sweep", cfg, "--out", str(out), "--workers", "0"])
    assert info.value.code == 2 and "--workers" in capsys.readouterr().err
