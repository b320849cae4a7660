"""Training several seeds of one recipe and keeping the best: ``fgw-service train --seeds``.

One DQN seed is fragile (the same recipe can land several Mbit/s apart from one seed to the
next), so ``fgw-service train CONFIG --seeds 0-7 --out DIR`` trains every seed as its own job
(:mod:`fgw_service.jobs`: inline, ``--workers N`` processes or ``--ray``), validates each, and
keeps the best. DIR receives:

* ``seeds/<seed>/``: that seed's training, exactly what ``fgw-service train CONFIG --seed <seed>
  --out DIR/seeds/<seed>`` writes (its ``command.txt`` says so), with ``seed_validation.json``;
* ``model.zip``, ``config.yaml``: copies of the selected seed's;
* ``summary.json``: the selected seed's summary, plus ``seed_selection`` (the table below);
* ``command.txt``: the ``--seeds`` command line that made DIR;
* ``seeds.json`` and ``seeds.md``: every seed's validation, the selected one, and the spread.

Validation: the scenario's ``training.validation`` when it is set (each seed's ``model.zip`` is
then its best validated checkpoint, and that checkpoint's figure is the seed's), else
:data:`DEFAULT_VALIDATION`: the greedy policy of the final model flown from the evaluation's
fixed start on seeds 1000-1002, apart from the evaluation seeds (0-11 and up) and the held-out
suite. The figure is the mean last-20 s minimum throughput over the balanced nodes (Mbit/s), the
evaluation's headline; the best mean wins, the lower seed on a tie.

Each job carries its seed, so the seeds' results do not depend on the backend: the same seeds
give the same models and the same table inline, on a process pool and on Ray.
"""

from __future__ import annotations

import json
import shlex
import shutil
import statistics
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from fgw_service.atomic import atomic_save, atomic_write_text
from fgw_service.config import Scenario, ValidationSettings
from fgw_service.jobs import Backend, Job, prepare, run_jobs

__all__ = ["DEFAULT_VALIDATION", "SHIPPED_BACK", "seeds_table", "train_seed", "train_seeds"]

#: a seed's outputs its job hands back to the driver, which writes them into DIR/seeds/<seed>/
#: (the same bytes where the filesystem is shared); checkpoints/ and tb/ stay where it trained
SHIPPED_BACK = ("model.zip", "config.yaml", "summary.json", "command.txt", "seed_validation.json")

#: the validation used to rank seeds when the scenario sets none: 3 episodes on seeds 1000-1002
DEFAULT_VALIDATION = ValidationSettings(episodes=3, first_seed=1000)


def train_seed(
    scenario: Scenario,
    out_dir: str,
    seed: int,
    timesteps: int | None,
    n_envs: int | None,
    resume: bool,
    command: Sequence[str],
) -> dict[str, Any]:
    """One job: train ``seed`` into ``out_dir`` and validate it; its row of the seeds table.

    With ``resume``, a seed whose training already reached its budget and was validated (its
    ``seed_validation.json`` says so) is handed back as it is, neither retrained nor validated
    again: a long ``--seeds`` run can be done in pieces, each ``--resume`` going on with the
    seeds not yet finished."""
    from fgw_service.policy.train import load_policy, train, validate

    out = Path(out_dir)
    budget = scenario.training.timesteps if timesteps is None else int(timesteps)
    done = _finished(out, budget) if resume else None
    if done is not None:
        return {**done, "files": {name: (out / name).read_bytes() for name in SHIPPED_BACK}}
    summary = train(
        scenario,
        out,
        timesteps=timesteps,
        seed=seed,
        n_envs=n_envs,
        resume=resume,
        progress=False,
        command=command,
    )
    if scenario.training.validation is not None and summary["selected_step"] is not None:
        step = summary["selected_step"]
        chosen = next(v for v in summary["validations"] if v["step"] == step)
        figure = {k: chosen[k] for k in ("mean_last20s_min_mbps", "last20s_min_mbps")}
        source = "training.validation"
    else:
        step = summary["timesteps"]
        figure = validate(scenario, load_policy(out / "model.zip"), DEFAULT_VALIDATION)
        source = "default"
    row = {
        "seed": int(seed),
        "validation_source": source,
        **figure,
        "step": int(step),
        "timesteps": summary["timesteps"],
        "wall_s": summary["wall_s"],
    }
    atomic_write_text(out / "seed_validation.json", json.dumps(row, indent=1) + "\n")
    # the small outputs travel back with the result: no filesystem shared with the driver needed
    return {**row, "files": {name: (out / name).read_bytes() for name in SHIPPED_BACK}}


def _finished(out: Path, budget: int) -> dict[str, Any] | None:
    """The seed's row when ``out`` holds a training finished at ``budget`` steps and its
    validation (every file the driver gets back), else None."""
    try:
        row = json.loads((out / "seed_validation.json").read_text(encoding="utf-8"))
        summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    complete = (
        not summary.get("interrupted")
        and summary.get("timesteps") == row.get("timesteps")
        and int(row.get("timesteps", -1)) >= budget
        and all((out / name).exists() for name in SHIPPED_BACK)
    )
    return row if complete else None


def train_seeds(
    scenario: Scenario,
    out_dir: str | Path,
    seeds: Sequence[int],
    timesteps: int | None = None,
    n_envs: int | None = None,
    resume: bool = False,
    backend: Backend | None = None,
    progress: Callable[[str, int, int], None] | None = None,
    command: Sequence[str] = ("fgw-service",),
    seed_command: Callable[[int], Sequence[str]] | None = None,
) -> dict[str, Any]:
    """Train every seed as its own job, keep the best (module docstring); the seeds table.

    ``seed_command(seed)`` is the single-seed command line recorded in ``seeds/<seed>/``.
    Seeds whose job failed are in the table's ``failed`` with the reason, never selected; when
    none finished, :class:`~fgw_service.jobs.JobsFailed` names each."""
    from fgw_service.jobs import JobsFailed
    from fgw_service.policy.train import check_resumable

    seeds = [int(s) for s in seeds]
    if not seeds:
        raise ValueError("seeds: give at least one seed")
    if len(set(seeds)) != len(seeds) or min(seeds) < 0:
        raise ValueError(f"seeds: expected distinct seeds >= 0, got {seeds}")
    out = Path(out_dir)
    if resume:  # a seed trained from an edited recipe is not kept as if it were this one's
        for s in seeds:
            check_resumable(out / "seeds" / str(s), scenario)
    prepare(backend, [__name__, "fgw_service.policy.train"])  # torch loads meanwhile
    if not resume:
        held = [p for p in [out, *(out / "seeds" / str(s) for s in seeds)]
                if (p / "model.zip").exists()]
        if held:
            raise ValueError(
                f"--out {out}: {held[0]} already holds a trained model.zip; "
                "use --resume or a new DIR"
            )
    (out / "seeds").mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "command.txt", shlex.join(command) + "\n")
    jobs = [
        Job(
            name=f"seed {s}",
            fn=train_seed,
            args=(scenario, str(out / "seeds" / str(s)), s, timesteps, n_envs, resume,
                  list(seed_command(s)) if seed_command else list(command)),
            imports=("fgw_service.policy.train",),  # torch, stable-baselines3: loaded once
        )
        for s in seeds
    ]
    report = run_jobs(jobs, backend, progress)
    rows = []
    for s in seeds:
        if f"seed {s}" not in report.results:
            continue
        row = dict(report.results[f"seed {s}"])
        for name, data in row.pop("files").items():
            atomic_save(lambda tmp, b=data: Path(tmp).write_bytes(b), out / "seeds" / str(s) / name)
        rows.append(row)
    failed = {
        name.removeprefix("seed "): why.strip().splitlines()[-1]
        for name, why in report.failed.items()
    }
    if not rows:
        raise JobsFailed(
            f"every seed failed on the {report.backend} backend: "
            + "; ".join(f"seed {s}: {why}" for s, why in failed.items())
        )
    best = max(rows, key=lambda r: (r["mean_last20s_min_mbps"], -r["seed"]))
    means = [r["mean_last20s_min_mbps"] for r in rows]
    validation = scenario.training.validation or DEFAULT_VALIDATION
    table = {
        "scenario": scenario.name,
        "validation": {
            "source": rows[0]["validation_source"],
            **validation.model_dump(),
            "figure": "mean last-20 s minimum throughput over the balanced nodes (Mbit/s)",
        },
        "seeds": rows,
        "failed": failed,
        "selected_seed": best["seed"],
        "spread_mbps": {
            "best": max(means),
            "worst": min(means),
            "mean": round(statistics.fmean(means), 4),
            "stdev": round(statistics.stdev(means), 4) if len(means) > 1 else 0.0,
        },
        "backend": report.backend,
        "command": shlex.join(command),
    }
    atomic_write_text(out / "seeds.json", json.dumps(table, indent=1) + "\n")
    atomic_write_text(out / "seeds.md", seeds_table(table))
    chosen = out / "seeds" / str(best["seed"])
    for name in ("model.zip", "config.yaml"):
        atomic_save(lambda tmp, src=chosen / name: shutil.copyfile(src, tmp), out / name)
    summary = json.loads((chosen / "summary.json").read_text(encoding="utf-8"))
    summary["command"] = shlex.join(command)
    summary["seed_selection"] = {k: table[k] for k in ("selected_seed", "validation",
                                                       "spread_mbps", "failed")}
    summary["seed_selection"]["seeds"] = {r["seed"]: r["mean_last20s_min_mbps"] for r in rows}
    atomic_write_text(out / "summary.json", json.dumps(summary, indent=2) + "\n")
    return table


def seeds_table(table: dict[str, Any]) -> str:
    """The seeds table as Markdown: one row per seed, the selected one marked, then the spread."""
    v = table["validation"]
    seeds = range(v["first_seed"], v["first_seed"] + v["episodes"])
    lines = [
        f"# {table['scenario']}: {len(table['seeds'])} seeds trained",
        "",
        f"Validation ({v['source']}): {v['figure']}, greedy policy from the fixed start, "
        f"validation seeds {seeds[0]}-{seeds[-1]}.",
        "",
        "| seed | mean (Mbit/s) | per episode (Mbit/s) | step kept | selected |",
        "|---:|---:|---|---:|:---:|",
    ]
    for r in table["seeds"]:
        per = ", ".join(f"{x:.2f}" for x in r["last20s_min_mbps"])
        mark = "yes" if r["seed"] == table["selected_seed"] else ""
        lines.append(
            f"| {r['seed']} | {r['mean_last20s_min_mbps']:.2f} | {per} | {r['step']} | {mark} |"
        )
    for s, why in table["failed"].items():
        lines.append(f"| {s} | failed: {why} | | | |")
    sp = table["spread_mbps"]
    span = sp["best"] - sp["worst"]
    lines += [
        "",
        f"Spread over the seeds: best {sp['best']:.2f}, worst {sp['worst']:.2f} "
        f"({span:.2f} Mbit/s apart), mean {sp['mean']:.2f}, standard deviation "
        f"{sp['stdev']:.2f} Mbit/s.",
        "",
        f"Made with: `{table['command']}`",
        "",
    ]
    return "\n".join(lines)
