"""``fgw-service run|report|demo``: the daemon's subcommands (registered by fgw_service.cli)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from fgw_service.cliargs import positive_float as _positive_float

__all__ = ["register"]


def _cmd_run(args: argparse.Namespace) -> int:
    from fgw_service.config import load_scenario
    from fgw_service.policy.shipped import shipped_policy
    from fgw_service.policy.train import load_policy
    from fgw_service.service.record import check_record_free
    from fgw_service.service.run import RECORD_NAME, endpoints_for, run_service, signing_key_for

    check_record_free(Path(args.log) / RECORD_NAME, args.append)  # before loading anything
    scenario = load_scenario(args.config)
    endpoints = endpoints_for(scenario, args.fgw, args.fap)  # bad URLs fail before anything else
    signing_key_for(scenario)
    if args.metrics == "iface" or (args.metrics is None and scenario.service.metrics == "iface"):
        from fgw_service.service.metrics import IfaceMetrics

        IfaceMetrics(scenario)  # a missing iface_links block: one line, exit 2
    if args.controller == "relock":
        if args.policy is not None:
            raise ValueError("--policy: not used with --controller relock (it needs no policy)")
        from fgw_service.policy.relock import RelockController

        policy = RelockController(scenario)  # measures its prior: a few seconds per link
        flying = "controller relock (closed loop, no policy)"
    else:
        policy_path = args.policy or shipped_policy(scenario.name)
        from fgw_service.policy.general import is_general_model, pilot_for

        policy = load_policy(policy_path, scenario)
        general = " (general)" if is_general_model(policy) else ""
        policy = pilot_for(policy, scenario)
        flying = f"policy {policy_path}{general}"
    print(
        f"fgw-service run: scenario {scenario.name}, {flying}, "
        f"vehicles {', '.join(endpoints)}; record in {Path(args.log) / 'flight.jsonl'}",
        flush=True,
    )
    result = run_service(
        scenario,
        policy,
        endpoints,
        args.log,
        metrics=args.metrics,
        quiet=args.quiet,
        duration_s=args.duration,
        verbose=args.verbose,
        append=args.append,
    )
    print(
        f"fgw-service run: {result['reason']}; {result['decisions']} decisions, "
        f"{result['refusals']} refused setpoints; record {result['record']} "
        f"(run {result['run']})",
        flush=True,
    )
    if result["gave_up"]:
        return 3
    return 1 if result["decisions"] == 0 and result["reason"].startswith("no heartbeat") else 0


def _cmd_report(args: argparse.Namespace) -> int:
    from fgw_service.service.report import (
        describe_runs,
        draw_figures,
        load_flight,
        skipped_warning,
        summarize,
        write_json,
    )

    flight = load_flight(args.log, run=args.run)
    warning = skipped_warning(args.log, flight)
    if warning is not None:
        print(f"fgw-service report: {warning}", file=sys.stderr)
    print(f"read {describe_runs(flight)}")
    summary = summarize(flight)
    paths = draw_figures(flight, args.out)
    write_json(Path(args.out) / "summary.json", summary)
    print(
        f"{summary['decisions']} decisions; last-20 s minimum throughput "
        f"{summary['last20s_min_throughput_mbps']:.2f} Mbit/s"
    )
    for p in paths:
        print(f"wrote {p}")
    print(f"wrote {Path(args.out) / 'summary.json'}")
    return 0


def _cmd_demo(args: argparse.Namespace) -> int:
    from fgw_service.service.demo import format_summary, run_demo

    summary = run_demo(
        args.scenario,
        args.out,
        policy_path=args.policy,
        speedup=args.speedup,
        duration_s=args.duration,
        metrics=args.metrics,
        quiet=args.quiet,
        say=lambda m: print(m, flush=True),
    )
    print(format_summary(summary), flush=True)
    # interrupted as train is: 128 + the signal's number (130 for Ctrl-C)
    return {"SIGINT": 130, "SIGTERM": 143}.get(summary.get("interrupted") or "", 0)


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``run``, ``report`` and ``demo`` to the ``fgw-service`` parser."""
    p = sub.add_parser(
        "run",
        help="fly the FGW over MAVLink with a trained policy (the daemon)",
        description="Connect to the FGW's and the FAPs' autopilots, take off (or wait for the "
        "operator, per service.takeoff), then every decision interval of the FGW's clock send "
        "the policy's 25 m setpoint as SET_POSITION_TARGET_LOCAL_NED, within the geofence. "
        "SIGINT/SIGTERM: hold and exit. Writes LOG/flight.jsonl and LOG/service.log.",
    )
    p.add_argument("config", help="scenario YAML file (its 'service' block: docs/service.md)")
    p.add_argument("--policy", metavar="MODEL", help="a model.zip (default: the shipped one)")
    p.add_argument(
        "--controller",
        choices=("policy", "relock"),
        default="policy",
        help="what decides the moves: the trained policy, or relock, the closed-loop rate-lock "
        "controller (no policy file; docs/policy.md)",
    )
    p.add_argument(
        "--fgw",
        metavar="URL",
        help="the FGW's MAVLink endpoint, e.g. "
        "udpout:127.0.0.1:5760 (default: service.endpoints or the SITL's)",
    )
    p.add_argument(
        "--fap",
        metavar="URL",
        action="append",
        help="a FAP's endpoint, once per FAP in the config's order",
    )
    p.add_argument(
        "--metrics",
        choices=("sitl", "model", "iface"),
        help="where link throughput comes from (default: service.metrics)",
    )
    p.add_argument("--log", metavar="DIR", default="fgw-log", help="record directory")
    p.add_argument(
        "--append",
        action="store_true",
        help="add this run to an existing LOG/flight.jsonl under its own run id (default: "
        "refuse a record that already holds a run)",
    )
    p.add_argument(
        "--duration",
        type=_positive_float,
        metavar="S",
        help="stop after S seconds of flight under the policy (default: run on)",
    )
    p.add_argument("--quiet", action="store_true", help="no live view, only alerts")
    p.add_argument("-v", "--verbose", action="store_true", help="debug logging")
    p.set_defaults(func=_cmd_run, output_dirs={"log": "--log"})

    p = sub.add_parser(
        "report",
        help="figures and a summary from a flight record",
        description="Draw trajectory.png and throughput.png and write summary.json from a "
        "flight record (LOG is a flight.jsonl or the directory holding one).",
    )
    p.add_argument("log", metavar="LOG", help="flight.jsonl or its directory")
    p.add_argument("--out", metavar="DIR", required=True, help="output directory")
    p.add_argument(
        "--run",
        metavar="ID",
        help="which run of a record holding several (its id, or N for the N-th; default: the "
        "last)",
    )
    p.set_defaults(func=_cmd_report)

    p = sub.add_parser(
        "demo",
        help="the SITL and the daemon end to end, with a summary against the oracle",
        description="Start the SITL for a scenario as a subprocess, sped up, fly the FGW "
        "against it over UDP MAVLink with the shipped policy, and summarise the flight against "
        "the oracle (summary.json, flight.jsonl and figures in OUT).",
    )
    p.add_argument(
        "--scenario",
        default="asymmetric",
        choices=("asymmetric", "moving_fap", "two_faps"),
        help="which scenario",
    )
    p.add_argument("--out", metavar="DIR", default="fgw-demo", help="output directory")
    p.add_argument("--policy", metavar="MODEL", help="a model.zip (default: the shipped one)")
    p.add_argument(
        "--speedup",
        type=_positive_float,
        default=10.0,
        help="simulated seconds per wall second (default 10)",
    )
    p.add_argument(
        "--duration",
        type=_positive_float,
        metavar="S",
        help="seconds of flight under the policy (default: the episode length)",
    )
    p.add_argument(
        "--metrics",
        choices=("sitl", "model"),
        default="sitl",
        help="link metrics from the SITL's radio or the daemon's own model",
    )
    p.add_argument("--quiet", action="store_true", help="no live view")
    p.set_defaults(func=_cmd_demo)

