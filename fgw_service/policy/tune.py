"""Hyperparameter search over the DQN recipe with Ray Tune: ``fgw-service tune CONFIG``.

``fgw-service tune CONFIG --trials N --out DIR [--timesteps T] [--rungs R] [--ray [ADDRESS]]``
draws N recipes from :data:`SEARCH_SPACE` (Ray Tune's random search, seeded by ``--seed``), trains
each on the scenario (one CPU, one env a trial) in R rungs of T/R steps, validates the greedy
policy after every rung as ``train --seeds`` does (the scenario's ``training.validation``, else
:data:`~fgw_service.policy.seeds.DEFAULT_VALIDATION`: seeds 1000-1002, apart from the evaluation's)
and lets ASHA (asynchronous successive halving; grace period one rung, reduction factor 2) stop
the trials whose validation trails at a rung. DIR receives:

* ``best.yaml``: the scenario with the best trial's recipe in ``training.dqn`` and ``training.
  timesteps`` set to T: a config file to train from (``fgw-service train DIR/best.yaml``, or
  ``--seeds`` to guard against a lucky seed);
* ``tune.json`` and ``tune.md``: every trial's recipe, validation at each rung it reached, and
  whether ASHA stopped it;
* ``trials/<k>/``: each trial's training (the usual outputs); ``ray/``: Ray Tune's own records.

The search space (everything else in ``training.dqn`` stays the scenario's):

=========================  ============================================
``learning_rate``          log-uniform in [1e-4, 3e-3]
``gamma``                  one of 0.5, 0.8, 0.9, 0.95
``batch_size``             one of 32, 64, 128
``target_update_interval`` one of 250, 500, 1000, 2000
``exploration_fraction``   uniform in [0.1, 0.5]
``exploration_final_eps``  one of 0.02, 0.05, 0.1
``train_freq``             one of 1, 4, 8
``n_steps``                one of 1, 3, 5
``net_arch``               one of [64, 32], [64, 64], [128, 64]
=========================  ============================================

Needs the optional extra: ``pip install 'fgw-service[ray]'`` (docs/distributed.md).
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import yaml

from fgw_service.atomic import atomic_write_text
from fgw_service.config import Scenario, parse_scenario

__all__ = ["METRIC", "SEARCH_SPACE", "search_space", "tune_recipe"]

#: what ASHA and the selection maximise: the validation's mean last-20 s minimum (Mbit/s)
METRIC = "validation_mbps"

#: the documented search space, as (kind, arguments) pairs turned into Ray Tune's samplers
SEARCH_SPACE: dict[str, tuple[str, Any]] = {
    "learning_rate": ("loguniform", (1e-4, 3e-3)),
    "gamma": ("choice", [0.5, 0.8, 0.9, 0.95]),
    "batch_size": ("choice", [32, 64, 128]),
    "target_update_interval": ("choice", [250, 500, 1000, 2000]),
    "exploration_fraction": ("uniform", (0.1, 0.5)),
    "exploration_final_eps": ("choice", [0.02, 0.05, 0.1]),
    "train_freq": ("choice", [1, 4, 8]),
    "n_steps": ("choice", [1, 3, 5]),
    "net_arch": ("choice", [[64, 32], [64, 64], [128, 64]]),
}


def search_space() -> dict[str, Any]:
    """:data:`SEARCH_SPACE` as Ray Tune samplers."""
    from ray import tune

    make = {
        "loguniform": lambda a: tune.loguniform(*a),
        "uniform": lambda a: tune.uniform(*a),
        "choice": tune.choice,
    }
    return {name: make[kind](arg) for name, (kind, arg) in SEARCH_SPACE.items()}


def _recipe(config: dict[str, Any]) -> dict[str, Any]:
    """The searched settings of a trial's config, drawn numbers to 4 significant digits (what
    the trial trains with and best.yaml says are the same)."""
    return {k: float(f"{v:.4g}") if isinstance(v, float) else v
            for k, v in config.items() if k in SEARCH_SPACE}


def _with_recipe(scenario: Scenario, recipe: dict[str, Any], timesteps: int) -> Scenario:
    data = scenario.model_dump(mode="json")
    data["training"]["dqn"].update(_recipe(recipe))
    data["training"]["timesteps"] = int(timesteps)
    return parse_scenario(data, source=f"{scenario.name} (tuned recipe)")


def _trial(config: dict[str, Any]) -> None:
    """One trial (a Ray Tune function trainable): train in rungs, validate after each, report."""
    from ray import tune

    from fgw_service.policy.seeds import DEFAULT_VALIDATION
    from fgw_service.policy.train import load_policy, train, validate

    base = parse_scenario(config["scenario"], source="the tuned scenario")
    s = _with_recipe(base, config, config["timesteps"])
    trial = _trial_index(tune.get_context().get_trial_name())
    settings = s.training.validation or DEFAULT_VALIDATION
    data = s.model_dump(mode="json")
    data["training"].update(validation=None, n_envs=1, checkpoint_every_steps=10**9)
    s = parse_scenario(data, source=s.name)
    out = Path(config["out"]) / "trials" / f"{trial:03d}"
    rungs = config["rungs"]
    for rung in range(1, rungs + 1):
        steps = max(1, config["timesteps"] * rung // rungs)
        train(s, out, timesteps=steps, seed=config["seed"], n_envs=1, resume=rung > 1,
              progress=False, command=["fgw-service", "tune", "(trial)"])
        figure = validate(s, load_policy(out / "model.zip"), settings)
        tune.report({METRIC: figure["mean_last20s_min_mbps"], "timesteps": steps,
                     "trial": trial, "per_episode": figure["last20s_min_mbps"]})


def _trial_index(name: str) -> int:
    """Ray Tune's trial ids and names end in ``_<index>``: the index, from 0 in draw order."""
    return int(name.rsplit("_", 1)[-1])


def _progress(say: Callable[[str], None], rungs: int, count: int):
    """A Ray Tune callback that tells ``say`` each rung's validation and each trial's end."""
    from ray.tune import Callback

    class Progress(Callback):
        def __init__(self) -> None:
            self.ended = 0

        # Ray Tune passes these by keyword: the names are its own
        def on_trial_result(self, iteration, trials, trial, result, **info) -> None:
            say(f"trial {_trial_index(trial.trial_id)}: rung {result['training_iteration']}/"
                f"{rungs}, validation {result[METRIC]:.2f} Mbit/s")

        def on_trial_complete(self, iteration, trials, trial, **info) -> None:
            self.ended += 1
            say(f"trial {_trial_index(trial.trial_id)} ended ({self.ended}/{count} trials)")

    return Progress()


def tune_recipe(
    scenario: Scenario,
    out_dir: str | Path,
    trials: int,
    timesteps: int | None = None,
    rungs: int = 4,
    seed: int = 0,
    address: str | None = None,
    command: str = "fgw-service tune",
    progress: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Search the DQN recipe (module docstring); write best.yaml, tune.json and tune.md.
    ``progress`` hears each trial's validation at each rung and each trial's end."""
    try:
        import ray
        from ray import tune
        from ray.tune.schedulers import ASHAScheduler
        from ray.tune.search import BasicVariantGenerator
    except ImportError:
        raise ValueError(
            "tune needs Ray Tune: pip install 'fgw-service[ray]' (docs/distributed.md)"
        ) from None
    for name, value, low in (("trials", trials, 1), ("rungs", rungs, 1)):
        if isinstance(value, bool) or not isinstance(value, int) or value < low:
            raise ValueError(f"{name} must be an integer >= {low}, got {value!r}")
    timesteps = scenario.training.timesteps if timesteps is None else int(timesteps)
    if timesteps < rungs:
        raise ValueError(f"timesteps ({timesteps}) must be at least rungs ({rungs})")
    out = Path(out_dir).resolve()
    out.mkdir(parents=True, exist_ok=True)
    os.environ.setdefault("RAY_AIR_NEW_OUTPUT", "0")  # with verbose=0: no tables on the console
    started = not ray.is_initialized()
    if started:
        kwargs: dict[str, Any] = {"logging_level": "ERROR", "log_to_driver": False,
                                  "include_dashboard": False}
        if address:
            kwargs["address"] = address
        else:
            from fgw_service.jobs import _path

            os.environ["PYTHONPATH"] = os.pathsep.join(_path())
        ray.init(**kwargs)
    space = {
        **search_space(),
        "scenario": scenario.model_dump(mode="json"),
        "out": str(out),
        "timesteps": timesteps,
        "rungs": rungs,
        "seed": int(seed),
    }
    try:
        tuner = tune.Tuner(
            tune.with_resources(_trial, {"cpu": 1}),
            param_space=space,
            tune_config=tune.TuneConfig(
                num_samples=trials,
                scheduler=ASHAScheduler(metric=METRIC, mode="max", time_attr="training_iteration",
                                        max_t=rungs, grace_period=1, reduction_factor=2),
                search_alg=BasicVariantGenerator(random_state=seed),
            ),
            run_config=tune.RunConfig(
                storage_path=str(out / "ray"), name="tune", verbose=0,
                callbacks=[] if progress is None else [_progress(progress, rungs, trials)],
            ),
        )
        grid = tuner.fit()
    finally:
        if started:
            ray.shutdown()
    rows = []
    for k, result in enumerate(grid):
        cfg = result.config
        trial_id = (result.metrics or {}).get("trial_id")
        trial = _trial_index(trial_id) if trial_id else k
        history = [] if result.metrics_dataframe is None else [
            {"timesteps": int(r["timesteps"]), METRIC: float(r[METRIC])}
            for _, r in result.metrics_dataframe.iterrows()
        ]
        rows.append({
            "trial": trial,
            "recipe": _recipe(cfg),
            "rungs": history,
            "final": history[-1][METRIC] if history else None,
            "stopped_early": len(history) < rungs,
            "error": None if result.error is None else str(result.error).splitlines()[0],
        })
    rows.sort(key=lambda r: r["trial"])
    done = [r for r in rows if r["final"] is not None and math.isfinite(r["final"])
            and not r["stopped_early"]]
    if not done:
        raise ValueError("tune: no trial finished all its rungs: " + "; ".join(
            f"trial {r['trial']}: {r['error'] or 'stopped'}" for r in rows))
    best = max(done, key=lambda r: (r["final"], -r["trial"]))
    recipe = _with_recipe(scenario, best["recipe"], timesteps)
    header = (f"# {scenario.name}, DQN recipe from `{command}`: trial {best['trial']} of "
              f"{trials}, validation {best['final']:.2f} Mbit/s after {timesteps} steps\n")
    atomic_write_text(out / "best.yaml", header + yaml.safe_dump(
        recipe.model_dump(mode="json"), sort_keys=False))
    report = {"scenario": scenario.name, "metric": METRIC, "trials": rows,
              "best_trial": best["trial"], "timesteps": timesteps, "rungs": rungs,
              "seed": seed, "search_space": {k: list(v) for k, v in SEARCH_SPACE.items()},
              "command": command}
    atomic_write_text(out / "tune.json", json.dumps(report, indent=1) + "\n")
    atomic_write_text(out / "tune.md", _table(report))
    return report


def _table(report: dict[str, Any]) -> str:
    lines = [f"# {report['scenario']}: {len(report['trials'])} DQN recipes, ASHA over "
             f"{report['rungs']} rungs of {report['timesteps'] // report['rungs']} steps", "",
             "| trial | validation per rung (Mbit/s) | stopped early | recipe |",
             "|---:|---|:---:|---|"]
    for r in report["trials"]:
        per = ", ".join(f"{h[METRIC]:.2f}" for h in r["rungs"]) or (r["error"] or "-")
        mark = " (best)" if r["trial"] == report["best_trial"] else ""
        recipe = ", ".join(f"{k}={v}" for k, v in r["recipe"].items())
        lines.append(f"| {r['trial']}{mark} | {per} | {'yes' if r['stopped_early'] else ''} "
                     f"| {recipe} |")
    lines += ["", f"Made with: `{report['command']}`", ""]
    return "\n".join(lines)
