"""Suite evaluation: every scenario of a suite, every method, the same seeds, both horizons.

``fgw-service evaluate --suite DIR --out OUT`` evaluates each scenario file of ``DIR`` (the
held-out suite: ``--suite heldout``) as :func:`fgw_service.policy.evaluate.evaluate` does, at the
steady-state horizon by default (read at the paper's horizon too), and writes:

* ``OUT/suite.json``: per scenario the fresh oracle, each method's mean last-20-s minimum and its
  share of the oracle at each horizon (with the worst seed), the best applicable paper baseline,
  and the suite's mean and worst share per method and horizon;
* ``OUT/suite.md``: the same as a table, one row per scenario;
* ``OUT/scenarios/<name>/metrics.json`` and ``flights.json.gz``: each scenario's full evaluation
  (every run, and what every link saw), written by the driver from the job's result.

A scenario is one job (:mod:`fgw_service.jobs`): its oracle, then every method under every seed,
so ``--workers N`` or ``--ray`` spread the suite over cores or machines with the same figures. A
job carries its scenario's YAML and hands back its files, so workers need no shared disk; a
``--policy MODEL`` must be readable at the same path on every worker (the shipped policies are
in the package).

Policies: ``--policy MODEL`` flies on every scenario whose spaces it fits; a scenario named like a
paper scenario without ``--policy`` gets its shipped policy; any other scenario, and every one
with ``--no-policy`` (``policy_path=False``), is evaluated without a policy, and the table says
so.

Owns the suite's protocol (which scenarios, which policy where) and its summary; one scenario's
evaluation is :mod:`fgw_service.policy.evaluate`'s.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from fgw_service.atomic import atomic_write_bytes, atomic_write_text
from fgw_service.jobs import Backend, Job, prepare, require_all, run_jobs
from fgw_service.policy.baselines import BASELINES  # the best applicable one is the bar

__all__ = ["evaluate_scenario_file", "evaluate_suite", "suite_table"]

#: one link's settled curve (the oracle's) costs about as much CPU as this many seconds of an
#: evaluation episode on that link (measured on generated scenarios: 43-62 s)
ORACLE_EPISODE_S = 50.0


def _policy_for(scenario, policy_path: str | bool | None):
    """(model, path, note): the policy flown on ``scenario`` and why there is none."""
    from fgw_service.policy.general import model_mismatch
    from fgw_service.policy.shipped import SHIPPED_SCENARIOS, shipped_policy
    from fgw_service.policy.train import load_policy

    if policy_path is False:
        return None, None, "no policy: evaluated without one (--no-policy)"
    if policy_path is not None:
        model = load_policy(policy_path)
        why = model_mismatch(model, scenario)
        if why is None:
            return model, str(policy_path), None
        return None, None, f"no policy: {policy_path} does not fit ({why})"
    if scenario.name in SHIPPED_SCENARIOS:
        path = shipped_policy(scenario.name)
        return load_policy(path), str(path), None
    return None, None, "no policy: none given and none ships for this scenario"


def evaluate_scenario_file(
    path: str,
    text: str,
    seeds: Sequence[int],
    length_s: float | str | None,
    methods: Sequence[str] | None,
    policy_path: str | bool | None,
    flown_oracle: bool,
) -> dict[str, Any]:
    """One suite job: evaluate the scenario file ``path`` whose YAML is ``text`` (sent with the
    job: a worker on another machine needs no copy of the suite); its summary row (JSON-ready),
    with the evaluation's files under ``"files"`` (name -> bytes) for the driver to write."""
    import tempfile

    import yaml

    from fgw_service.config import parse_scenario
    from fgw_service.policy.evaluate import evaluate

    scenario = parse_scenario(yaml.safe_load(text), source=path)
    model, used, note = _policy_for(scenario, policy_path)
    wanted = None
    if methods is not None:
        wanted = [m for m in methods if m != "policy" or model is not None]
    with tempfile.TemporaryDirectory(prefix="fgw-suite-") as tmp:
        metrics = evaluate(
            scenario,
            tmp,
            model=model,
            policy_path=used,
            episodes=len(seeds),
            seed=int(seeds[0]),
            flown_oracle=flown_oracle,
            length_s=length_s,
            methods=wanted,
            figures=False,
        )
        files = {f.name: f.read_bytes() for f in sorted(Path(tmp).iterdir()) if f.is_file()}
    oracle = metrics["oracle"]["min_throughput_mbps"]
    row: dict[str, Any] = {
        "scenario": scenario.name,
        "file": str(path),
        "faps": len(scenario.faps),
        "traffic": scenario.traffic.mode,
        "oracle_min_throughput_mbps": oracle,
        "policy": used,
        "note": note,
        "methods": {},
    }
    for method, summary in metrics["summary"].items():
        per_seed = {
            h: [r["horizons"][h]["fraction_of_oracle"] for r in metrics["runs"][method]]
            for h in summary["horizons"]
        }
        row["methods"][method] = {
            h: {
                "last20s_min_throughput_mbps": v["last20s_min_throughput_mbps"],
                "fraction_of_oracle": v["fraction_of_oracle"],
                "worst_fraction_of_oracle": v["worst_fraction_of_oracle"],
                "per_seed_fraction_of_oracle": per_seed[h],
            }
            for h, v in summary["horizons"].items()
        }
    row["horizons"] = metrics["horizons"]
    row["best_baseline"] = {
        h: _best_baseline(row["methods"], h) for h in metrics["horizons"]
    }
    row["files"] = files
    return row


def _best_baseline(methods: dict[str, Any], horizon: str) -> dict[str, Any] | None:
    got = [(m, v[horizon]["fraction_of_oracle"]) for m, v in methods.items()
           if m in BASELINES and horizon in v]
    if not got:
        return None
    name, share = max(got, key=lambda mv: mv[1])
    return {"method": name, "fraction_of_oracle": share}


def _aggregate(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """The suite's mean and worst share per method and horizon, and how often each method fell
    below the scenario's best paper baseline."""
    out: dict[str, Any] = {}
    horizons = sorted({h for r in rows for h in r["horizons"]})
    methods = sorted({m for r in rows for m in r["methods"]}) + ["best_baseline"]
    for h in horizons:
        out[h] = {}
        for m in methods:
            shares, below = [], []
            for r in rows:
                if m == "best_baseline":
                    got = r["best_baseline"].get(h)
                    share = None if got is None else got["fraction_of_oracle"]
                else:
                    share = r["methods"].get(m, {}).get(h, {}).get("fraction_of_oracle")
                if share is None or not math.isfinite(share):
                    continue
                shares.append(share)
                bar = r["best_baseline"].get(h)
                if m != "best_baseline" and bar is not None:
                    below.append(share < bar["fraction_of_oracle"] - 1e-9)
            if not shares:
                continue
            worst = int(np.argmin(shares))
            out[h][m] = {
                "scenarios": len(shares),
                "mean_fraction_of_oracle": float(np.mean(shares)),
                "worst_fraction_of_oracle": float(shares[worst]),
                "below_best_baseline": int(sum(below)) if m != "best_baseline" else None,
            }
    return out


def _job_plan(
    scenario, seeds: Sequence[int], length_s, methods: Sequence[str] | None, policy_path
) -> tuple[float, tuple[str, ...]]:
    """A scenario job's (cost, imports): its work in link-seconds of episode (each method and
    seed flies an episode on every link, and each link's settled curve is worth
    :data:`ORACLE_EPISODE_S`), so the longest start first; and the modules its worker loads,
    the policy's (torch, stable-baselines3) only when a policy may fly."""
    from fgw_service.policy.evaluate import evaluation_length, method_names
    from fgw_service.policy.shipped import SHIPPED_SCENARIOS

    may_fly = policy_path is not False and (
        policy_path is not None or scenario.name in SHIPPED_SCENARIOS
    )
    asked = None if methods is None else [m for m in methods if m != "policy"]
    flown = len(method_names(scenario, has_policy=False, methods=asked))
    if may_fly and (methods is None or "policy" in methods):
        flown += 1
    links = len(scenario.links)
    length = evaluation_length(scenario, length_s)
    cost = links * (flown * len(seeds) * length + ORACLE_EPISODE_S)
    imports = ("fgw_service.policy.evaluate",)
    if may_fly:
        imports += ("fgw_service.policy.train",)
    return cost, imports


def _check_methods(files: Sequence[str | Path], methods: Sequence[str] | None) -> None:
    """Refuse, before any work, a method that does not apply to one of the scenarios."""
    from fgw_service.config import load_scenario
    from fgw_service.policy.evaluate import method_names

    if methods is None:
        return
    asked = [m for m in methods if m != "policy"]  # the policy flies where one fits
    for f in files:
        try:
            method_names(load_scenario(f), has_policy=False, methods=asked)
        except ValueError as err:
            raise ValueError(f"suite {Path(f).name}: {err}") from None


def evaluate_suite(
    files: Sequence[str | Path],
    out_dir: str | Path,
    seeds: Sequence[int],
    length_s: float | str | None = "steady",
    methods: Sequence[str] | None = None,
    policy_path: str | bool | None = None,
    flown_oracle: bool = False,
    backend: Backend | None = None,
    progress: Callable[[str, int, int], None] | None = None,
) -> dict[str, Any]:
    """Evaluate every scenario file; write ``suite.json``, ``suite.md`` and each scenario's
    ``metrics.json``; return the suite summary. ``policy_path``: a model for every scenario it
    fits, ``None`` for the shipped ones, ``False`` for none."""
    if not files:
        raise ValueError("suite: no scenario files")
    if not seeds:
        raise ValueError("suite: no seeds")
    if list(seeds) != list(range(int(seeds[0]), int(seeds[0]) + len(seeds))):
        raise ValueError(f"suite: seeds must be consecutive (K .. K+N-1), got {list(seeds)}")
    # the pool's workers load the evaluation while this process checks the suite (and loads
    # it); after the checks that need nothing loaded, so a wrong call starts no forkserver
    prepare(backend, [__name__, "fgw_service.policy.evaluate",
                      *(["fgw_service.policy.train"] if policy_path is not False else [])])
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    names = [Path(f).stem for f in files]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ValueError(f"suite: scenario files with the same name: {', '.join(dup)}")
    _check_methods(files, methods)
    from fgw_service.config import load_scenario

    jobs = []
    for name, f in zip(names, files, strict=True):
        cost, imports = _job_plan(load_scenario(f), seeds, length_s, methods, policy_path)
        jobs.append(Job(
            name=name,
            fn=evaluate_scenario_file,
            args=(str(f), Path(f).read_text(encoding="utf-8"), [int(v) for v in seeds],
                  length_s, None if methods is None else list(methods), policy_path,
                  flown_oracle),
            cost=cost,
            imports=imports,
        ))
    results = require_all(run_jobs(jobs, backend, progress))
    rows = []
    for name in names:  # each scenario's files written here, wherever its job ran
        row = dict(results[name])
        where = out / "scenarios" / name
        where.mkdir(parents=True, exist_ok=True)
        for file_name, data in row.pop("files").items():
            atomic_write_bytes(where / file_name, data)
        rows.append(row)
    suite = {
        "seeds": [int(v) for v in seeds],
        "length_s": length_s,
        "scenarios": rows,
        "summary": _aggregate(rows),
    }
    atomic_write_text(out / "suite.json", json.dumps(suite, indent=1) + "\n")
    atomic_write_text(out / "suite.md", suite_table(suite))
    return suite


def suite_table(suite: dict[str, Any]) -> str:
    """The suite as Markdown: per horizon, a row per scenario with each method's share of the
    fresh oracle, then the mean and worst rows."""
    rows = suite["scenarios"]
    methods = sorted({m for r in rows for m in r["methods"]})
    lines = [f"# Suite evaluation: seeds {suite['seeds']}", ""]
    for h, agg in suite["summary"].items():
        lines += [f"## horizon: {h}", ""]
        head = ["scenario", "FAPs", "oracle (Mbit/s)", *methods, "best baseline", "note"]
        lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        for r in rows:
            cells = [r["scenario"], str(r["faps"]), f"{r['oracle_min_throughput_mbps']:.2f}"]
            for m in methods:
                got = r["methods"].get(m, {}).get(h)
                cells.append("-" if got is None else f"{got['fraction_of_oracle']:.1%}")
            bar = r["best_baseline"].get(h)
            cells.append("-" if bar is None else bar["method"])
            cells.append(r["note"] or "")
            lines.append("| " + " | ".join(cells) + " |")
        for label, key in (("mean", "mean_fraction_of_oracle"),
                           ("worst", "worst_fraction_of_oracle")):
            cells = [f"**{label}**", "", ""]
            for m in methods:
                got = agg.get(m)
                cells.append("-" if got is None else f"{got[key]:.1%} ({got['scenarios']})")
            bb = agg.get("best_baseline")
            cells.append("-" if bb is None else f"{bb[key]:.1%} ({bb['scenarios']})")
            cells.append("")
            lines.append("| " + " | ".join(cells) + " |")
        below = [f"{m} {agg[m]['below_best_baseline']}" for m in methods
                 if m in agg and agg[m]["below_best_baseline"] is not None]
        lines += [
            "",
            "mean and worst over the scenarios each method applies to (their count in brackets); "
            "scenarios below their best paper baseline: " + ", ".join(below),
            "",
        ]
    return "\n".join(lines) + "\n"
