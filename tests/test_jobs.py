"""The job runner: the same results inline and on a process pool, failures named, a worker that
dies costs its job a retry, never the job."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from fgw_service.jobs import (
    InlineBackend,
    Job,
    JobsFailed,
    ProcessBackend,
    make_backend,
    require_all,
    run_jobs,
)


def square_with_seed(x: int, seed: int) -> tuple[int, float]:
    import numpy as np

    return x * x, float(np.random.default_rng(seed).random())


def fail(x: int) -> int:
    raise ValueError(f"bad input {x}")


def die_once(marker: str) -> str:
    """Kills its own worker the first time (as the OOM killer would), succeeds the second."""
    path = Path(marker)
    if not path.exists():
        path.write_text("died")
        os._exit(9)
    return "survived"


def always_die() -> None:
    os._exit(9)


def _jobs():
    return [Job(f"j{k}", square_with_seed, (k,), {"seed": 100 + k}) for k in range(6)]


def test_inline_and_process_pool_give_identical_results():
    seen = []
    inline = run_jobs(_jobs(), InlineBackend(), progress=lambda n, d, t: seen.append((d, t)))
    pooled = run_jobs(_jobs(), ProcessBackend(2))
    assert require_all(inline) == require_all(pooled)
    assert inline.results["j3"][0] == 9
    assert seen[-1] == (6, 6)


def test_a_raising_job_is_reported_by_name_and_the_others_finish():
    jobs = [*_jobs()[:2], Job("broken", fail, (7,))]
    for backend in (InlineBackend(), ProcessBackend(2)):
        report = run_jobs(jobs, backend)
        assert set(report.results) == {"j0", "j1"}
        assert "bad input 7" in report.failed["broken"]
        failed = r"1 of 3 jobs failed .*broken: ValueError: bad input 7"
        with pytest.raises(JobsFailed, match=failed):
            require_all(report)


@pytest.mark.timeout(120)
def test_a_killed_worker_costs_its_job_a_retry_not_the_job(tmp_path):
    jobs = [Job("fragile", die_once, (str(tmp_path / "marker"),)), *_jobs()[:3]]
    report = run_jobs(jobs, ProcessBackend(2, retries=2))
    assert report.results["fragile"] == "survived"
    assert report.attempts["fragile"] == 2
    assert set(report.results) == {"fragile", "j0", "j1", "j2"} and not report.failed


@pytest.mark.timeout(120)
def test_a_job_that_always_kills_its_worker_is_named_after_its_retries():
    report = run_jobs([Job("doomed", always_die), *_jobs()[:2]], ProcessBackend(2, retries=1))
    assert set(report.results) == {"j0", "j1"}
    assert "died in each of 2 attempts" in report.failed["doomed"]


def test_bad_arguments_name_the_parameter():
    with pytest.raises(ValueError, match="workers"):
        ProcessBackend(0)
    with pytest.raises(ValueError, match="duplicate names"):
        run_jobs([Job("a", fail, (1,)), Job("a", fail, (2,))])
    assert make_backend(1).name == "inline" and make_backend(3).name == "process"


# the Ray tests need the optional extra (pip install -e ".[ray]"); they skip without it


@pytest.mark.slow
@pytest.mark.timeout(300)
def test_ray_gives_the_pool_s_results_and_survives_a_killed_worker(tmp_path):
    pytest.importorskip("ray")
    from fgw_service.jobs import RayBackend

    pooled = require_all(run_jobs(_jobs(), ProcessBackend(2)))
    report = run_jobs(
        [
            *_jobs(),
            Job("fragile", die_once, (str(tmp_path / "marker"),)),
            Job("broken", fail, (3,)),
        ],
        RayBackend(num_cpus=2),
    )
    assert {k: v for k, v in report.results.items() if k != "fragile"} == pooled
    assert report.results["fragile"] == "survived"
    assert "bad input 3" in report.failed["broken"]
