"""``fgw-sitl CONFIG [--speedup K] [--base-port P] [--out HOST:PORT ...] [--log-dir DIR]``.

Parses the flags (bad input: one line on stderr naming the flag or file, exit status 2), builds
the server (:func:`build_server`) and runs it until SIGINT/SIGTERM or ``--duration``.
"""

from __future__ import annotations

import argparse
import logging
import os
import signal
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

__all__ = ["main", "build_server", "parse_out"]

_DESCRIPTION = """\
Serve every UAV of a scenario as an ArduPilot-Copter-like MAVLink 2 vehicle.
Vehicle i (0 the FGW, then the FAPs in the config's order) has system id i + 1
and listens on UDP 127.0.0.1:(P + 10 i). The vehicles are the shared world's
JSBSim models; the scenario's links run once per simulated second on the flown
positions and are published as NAMED_VALUE_FLOAT. Runs until SIGINT or
SIGTERM, or for --duration simulated seconds."""

_EPILOG = """\
examples:
  fgw-sitl configs/asymmetric.yaml --speedup 5
      then a ground station: mavproxy.py --master=udpout:127.0.0.1:5760
  fgw-sitl configs/two_faps.yaml --airborne --fap-missions --log-dir out/sitl

Bad input is one line on stderr naming the flag or file, exit status 2.
docs/sitl.md says what behaves like ArduPilot Copter and what does not."""


class _UsageError(Exception):
    pass


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2
        raise _UsageError(message)


def parse_out(text: str) -> tuple[str, int]:
    """``HOST:PORT`` to a (host, port) pair; ValueError naming ``--out`` otherwise."""
    host, sep, port = text.rpartition(":")
    if not sep or not host:
        raise ValueError(f"--out: expected HOST:PORT, got {text!r}")
    try:
        number = int(port)
    except ValueError:
        raise ValueError(f"--out: port must be a number, got {port!r}") from None
    if not 1 <= number <= 65535:
        raise ValueError(f"--out: port must lie in [1, 65535], got {number}")
    return host, number


def _check_ports(base_port: int, n_vehicles: int, config_name: str) -> None:
    """ValueError naming ``--base-port`` when the vehicles' ports do not fit below 65536."""
    from sitl.server import PORT_STEP

    highest = 65535 - PORT_STEP * (n_vehicles - 1)
    if not 1 <= base_port <= highest:
        raise ValueError(
            f"--base-port: must lie in [1, {highest}] for the {n_vehicles} UAVs of {config_name} "
            f"(vehicle i listens on P + {PORT_STEP} i), got {base_port}"
        )


def _log_handlers(log_dir: str | None) -> list[logging.Handler]:
    """stderr, and ``DIR/sitl.log`` with ``--log-dir``; ValueError when DIR cannot be made."""
    handlers: list[logging.Handler] = [logging.StreamHandler(sys.stderr)]
    if log_dir:
        try:
            Path(log_dir).mkdir(parents=True, exist_ok=True)
            handlers.append(logging.FileHandler(Path(log_dir) / "sitl.log", encoding="utf-8"))
        except OSError as exc:
            raise ValueError(f"--log-dir: cannot write to {log_dir}: "
                             f"{exc.strerror or exc}") from None
    return handlers


def _signing(key_file: str | None, key_env: str | None) -> Any:
    from sitl.codec import SigningConfig, signing_key_from_text

    if key_file and key_env:
        raise ValueError("--signing-key-file and --signing-key-env: give one, not both")
    if key_file:
        try:
            text = Path(key_file).read_text(encoding="utf-8")
        except OSError as exc:
            raise ValueError(
                f"--signing-key-file: cannot read {key_file}: {exc.strerror}"
            ) from None
        try:
            return SigningConfig(signing_key_from_text(text))
        except ValueError as exc:
            raise ValueError(f"--signing-key-file: {key_file}: {exc}") from None
    if key_env:
        text = os.environ.get(key_env)
        if not text:
            raise ValueError(f"--signing-key-env: environment variable {key_env} is not set")
        return SigningConfig(signing_key_from_text(text))
    return None


def _config_signing(scenario: Any, config_path: Path) -> tuple[str | None, str | None]:
    """The signing key's file or variable named in the config's ``service`` block, if any.

    The SITL and the daemon read the same block, so one config signs both ends; a relative
    key file is relative to the config file's directory.
    """
    service = getattr(scenario, "service", None)
    key_file = getattr(service, "signing_key_file", None)
    key_env = getattr(service, "signing_key_env", None)
    if key_file and not Path(key_file).is_absolute():
        key_file = str(config_path.resolve().parent / key_file)
    return key_file, key_env


def build_server(
    scenario: Any,
    speedup: float = 1.0,
    base_port: int = 5760,
    outs: Sequence[tuple[str, int]] = (),
    airborne: bool = False,
    seed: int = 0,
    signing: Any = None,
    log_dir: str | Path | None = None,
    host: str = "127.0.0.1",
    fap_missions: bool = False,
) -> Any:
    """The scenario's SITL: world, one :class:`~sitl.vehicle.CopterVehicle` per UAV, server."""
    from fgw_service.flight.frames import GeoFrame
    from fgw_service.world import flight_limits
    from sitl.ardupilot import CopterMode
    from sitl.codec import MavEncoder
    from sitl.mission import schedule_mission
    from sitl.server import SitlServer
    from sitl.vehicle import CopterVehicle, VehicleConfig
    from sitl.world import SitlWorld

    world = SitlWorld.from_scenario(scenario, seed=seed, airborne=airborne)
    world.warm_up()
    geo = GeoFrame.from_home(scenario.venue.home)
    limits = flight_limits(scenario)
    vehicles = []
    for i, (name, airframe) in enumerate(zip(world.names, world.vehicles, strict=True)):
        cfg = VehicleConfig(
            name=name,
            sysid=i + 1,
            geo=geo,
            venue_width_m=scenario.venue.width_m,
            venue_height_m=scenario.venue.height_m,
            speedup=speedup,
            limits=limits,
        )
        v = CopterVehicle(cfg, airframe, MavEncoder(i + 1, 1, signing))
        if airborne:
            # A hovering start is an airborne vehicle in GUIDED (FAPs fly their schedule).
            v.start_in_mode(CopterMode.GUIDED)
        node = world.topology.uavs[i]
        if fap_missions and node.waypoints:
            wps = [(w.t_s, (w.position_m[0], w.position_m[1],
                            w.position_m[2] if len(w.position_m) == 3 else
                            scenario.venue.altitude_m)) for w in node.waypoints]
            v.load_mission(schedule_mission(wps, scenario.position3_m(node), geo.enu_to_geodetic,
                                            scenario.venue.altitude_m, limits.max_speed_mps))
        vehicles.append(v)
    return SitlServer(world, vehicles, base_port=base_port, host=host, outs=outs,
                      speedup=speedup, signing=signing, log_dir=log_dir)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``fgw-sitl``."""
    parser = _Parser(prog="fgw-sitl", description=_DESCRIPTION, epilog=_EPILOG,
                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("config", metavar="CONFIG", help="a scenario YAML file (configs/*.yaml)")
    parser.add_argument("--speedup", type=float, default=1.0, metavar="K",
                        help="simulated seconds per wall second; 1 is real time, a huge value "
                        "(1e9) runs as fast as the machine can (default: %(default)g)")
    parser.add_argument("--base-port", type=int, default=5760, metavar="P",
                        help="UDP port of vehicle 0; vehicle i listens on P + 10 i, ArduPilot "
                        "SITL's numbering (default: %(default)s)")
    parser.add_argument("--out", action="append", default=[], metavar="HOST:PORT",
                        help="also push every vehicle's stream to this listening ground station "
                        "(repeatable; default: only to peers that send first)")
    parser.add_argument("--log-dir", metavar="DIR",
                        help="write sitl.log and sitl_record.jsonl (a line per simulated second) "
                        "here (default: log to stderr only)")
    parser.add_argument("--airborne", action="store_true",
                        help="start the UAVs hovering, armed, in GUIDED at their start positions "
                        "(default: landed, disarmed, in STABILIZE)")
    parser.add_argument("--fap-missions", action="store_true",
                        help="preload every FAP's waypoint schedule as its mission, flown with "
                        "AUTO and MISSION_START")
    parser.add_argument("--seed", type=int, default=0, metavar="N",
                        help="seed of the links' and the flight model's generators "
                        "(default: %(default)s)")
    parser.add_argument("--duration", type=float, default=None, metavar="S",
                        help="stop after S simulated seconds (default: run until stopped)")
    parser.add_argument("--signing-key-file", metavar="FILE",
                        help="sign with the MAVLink 2 key in FILE: 64 hex digits, or a passphrase "
                        "hashed as MAVProxy's 'signing setup' does (default: the key named in "
                        "the config's service block, else no signing)")
    parser.add_argument("--signing-key-env", metavar="VAR",
                        help="... or with the key in environment variable VAR")
    parser.add_argument("-v", "--verbose", action="store_true", help="log at debug level")
    try:
        args = parser.parse_args(argv)
        if not (args.speedup > 0 and args.speedup < float("inf")):
            raise ValueError(f"--speedup: must be a positive number, got {args.speedup}")
        if not 1 <= args.base_port <= 65535:
            raise ValueError(f"--base-port: must lie in [1, 65535], got {args.base_port}")
        if args.seed < 0:
            raise ValueError(f"--seed: must be a non-negative integer, got {args.seed}")
        if args.duration is not None and not args.duration > 0:
            raise ValueError(f"--duration: must be positive, got {args.duration}")
        outs = [parse_out(o) for o in args.out]
        from fgw_service.config import ConfigError, load_scenario

        try:
            scenario = load_scenario(args.config)
        except ConfigError as exc:
            raise ValueError(str(exc).splitlines()[0]) from None
        from fgw_service.topology import Topology

        n_uavs = len(Topology.from_scenario(scenario).uavs)
        _check_ports(args.base_port, n_uavs, Path(args.config).name)
        key_file, key_env = args.signing_key_file, args.signing_key_env
        if not key_file and not key_env:
            key_file, key_env = _config_signing(scenario, Path(args.config))
        signing = _signing(key_file, key_env)
        handlers = _log_handlers(args.log_dir)
    except (_UsageError, ValueError) as exc:
        print(f"fgw-sitl: error: {exc}", file=sys.stderr)
        return 2

    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.INFO,
                        format="%(asctime)s %(levelname)s %(name)s: %(message)s",
                        handlers=handlers, force=True)
    try:
        server = build_server(scenario, speedup=args.speedup, base_port=args.base_port,
                              outs=outs, seed=args.seed,
                              airborne=args.airborne or scenario.sitl.start == "airborne",
                              signing=signing, log_dir=args.log_dir,
                              fap_missions=args.fap_missions)
        endpoints = server.open()
    except OSError as exc:
        print(f"fgw-sitl: error: {exc}", file=sys.stderr)
        return 2
    for v, (name, host, port) in zip(server.vehicles, endpoints, strict=True):
        print(f"{name}: sysid {v.sysid} udp {host}:{port} "
              f"(MAVProxy --master=udpout:{host}:{port}, MAVSDK udpout://{host}:{port})")
    for host, port in outs:
        print(f"pushing every vehicle to {host}:{port}")
    print(f"speedup {args.speedup:g}, signing {'on' if signing else 'off'}; "
          "Ctrl-C or SIGTERM stops", flush=True)

    def _stop(signum: int, _frame: Any) -> None:
        logging.getLogger("sitl").info("signal %d: stopping", signum)
        server.stop()

    signal.signal(signal.SIGINT, _stop)
    signal.signal(signal.SIGTERM, _stop)
    try:
        server.run(duration_s=args.duration)
    finally:
        server.close()
    print(f"stopped at simulation time {server.world.time_s:.1f} s", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
