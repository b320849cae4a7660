"""``fgw-service``: the command line. Thin: parse, call the library, print.

Bad input (a flag, a config file, a value the library refuses) ends in one line on stderr naming
the thing and the problem, and exit status 2; set ``FGW_DEBUG=1`` to see the traceback instead.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Callable, Sequence
from typing import NoReturn

import yaml

from fgw_service import __version__
from fgw_service.config import ConfigError, Scenario, load_scenario

PROG = "fgw-service"
EXIT_USAGE = 2


class UsageError(Exception):
    """Bad input from the command line: printed as one line, exit status 2."""


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line (no usage dump) with exit status 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n")


# --- check ------------------------------------------------------------------------------------
def describe_scenario(scenario: Scenario) -> str:
    """A readable account of what a scenario describes, defaults filled in."""
    v = scenario.venue
    lines = [
        f"scenario {scenario.name}: {scenario.description}".rstrip(": "),
        f"venue: {v.width_m:g} m x {v.height_m:g} m, flight altitude {v.altitude_m:g} m, "
        f"home {v.home.lat_deg:.6f}, {v.home.lon_deg:.6f}, {v.home.alt_m:g} m",
        "nodes:",
    ]
    for node in scenario.nodes:
        x, y, z = scenario.position3_m(node)
        extra = f", {len(node.waypoints)} waypoints" if node.waypoints else ""
        lines.append(f"  {node.name:<10} {node.role.value:<8} at ({x:g}, {y:g}, {z:g}) m{extra}")
    lines.append("links:")
    for link in scenario.links:
        lines.append(
            f"  {link.source} -> {link.sink}: {link.tx_power_dbm:g} dBm, Friis at "
            f"{link.friis_frequency_ghz:g} GHz, min RSSI "
            f"{'off' if link.min_rssi_dbm is None else f'{link.min_rssi_dbm:g} dBm'}, "
            f"{link.rate_manager}, {link.offered_load_mbps:g} Mbit/s of {link.packet_bytes} B"
        )
    lines.append("settings (defaults filled in):")
    full = scenario.model_dump(mode="json")
    lines.append(yaml.safe_dump(full, sort_keys=False, default_flow_style=False).rstrip())
    return "\n".join(lines)


def _cmd_check(args: argparse.Namespace) -> int:
    scenario = load_scenario(args.config)
    if args.format == "json":
        print(json.dumps(scenario.model_dump(mode="json"), indent=2))
    else:
        print(describe_scenario(scenario))
        print(f"{args.config}: valid")
    return 0


def _add_check(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "check",
        help="validate a scenario file and print what it describes",
        description="Validate a scenario YAML and print its nodes, links and settings, "
        "defaults filled in. Exit status 0 when valid, 2 with one line naming the key otherwise.",
    )
    p.add_argument("config", help="scenario YAML file")
    p.add_argument("--format", choices=("text", "json"), default="text", help="output format")
    p.set_defaults(func=_cmd_check)


# --- the parser -------------------------------------------------------------------------------
def _registrars() -> list[Callable[[argparse._SubParsersAction], None]]:
    """Every subcommand that exists; a room's commands join when the room lands."""
    return [_add_check]


def build_parser() -> argparse.ArgumentParser:
    """The ``fgw-service`` argument parser with every subcommand that exists."""
    parser = _Parser(
        prog=PROG,
        description="Rate-adaptation-aware positioning of Flying Gateway relay drones.",
    )
    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for register in _registrars():
        register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``fgw-service``; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    func = getattr(args, "func", None)
    if func is None:
        parser.print_help()
        return EXIT_USAGE
    try:
        return int(func(args) or 0)
    except (ConfigError, UsageError, ValueError, TypeError) as exc:
        if os.environ.get("FGW_DEBUG"):
            raise
        message = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        print(f"{PROG} {args.command}: error: {message}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print(f"{PROG} {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
