"""``fgw-service radio curve|step``: print the link model's static curve or step response.

Every link flag defaults to ns-3 3.44's value (16.0206 dBm, Friis at 5.15 GHz, MinimumRssi
-82 dBm, Minstrel-HT, TableBasedErrorRateModel), so that the output compares directly with an
ns-3 run of the same link. Output is CSV (``distance_m,snr_db,mean_mbps,min_mbps,max_mbps`` for
``curve``, ``t_start_s,mbps`` for ``step``) or JSON.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
from typing import Any

from . import defaults as d
from .link import ERROR_MODELS, RATE_MANAGERS, LinkParams
from .sweep import curve, distances, step


def _min_rssi(text: str) -> float | None:
    if text.strip().lower() == "none":
        return None
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number in dBm or 'none', got {text!r}"
                                         ) from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value


def _add_link_flags(p: argparse.ArgumentParser) -> None:
    p.add_argument("--tx-power-dbm", type=float, default=d.TX_POWER_DBM,
                   help="transmit power of both ends, dBm (ns-3 default 16.0206)")
    p.add_argument("--friis-frequency-ghz", type=float, default=d.FRIIS_FREQUENCY_HZ / 1e9,
                   help="frequency of the Friis loss, GHz (ns-3 FriisPropagationLossModel "
                        "default 5.15, whatever the channel)")
    p.add_argument("--min-rssi-dbm", type=_min_rssi, default=d.PREAMBLE_MIN_RSSI_DBM,
                   help="preamble-detection RSSI floor, dBm, or 'none' to disable preamble "
                        "detection (ns-3 ThresholdPreambleDetectionModel default -82)")
    p.add_argument("--rate-manager", choices=RATE_MANAGERS, default="minstrel-ht",
                   help="rate adaptation: ns-3's Minstrel-HT, the ideal manager (best MCS for "
                        "the SNR) or a constant MCS")
    p.add_argument("--error-model", choices=ERROR_MODELS, default="table",
                   help="frame error model: ns-3's TableBasedErrorRateModel or "
                        "YansErrorRateModel")
    p.add_argument("--constant-mcs", type=int, default=7,
                   help="MCS of the constant rate manager")
    p.add_argument("--seed", type=int, default=1, help="random seed of the link")
    p.add_argument("--offered-load-mbps", type=float, default=d.OFFERED_LOAD_MBPS,
                   help="UDP load offered, Mbit/s")
    p.add_argument("--packet-bytes", type=int, default=d.PACKET_BYTES,
                   help="UDP payload per packet, bytes")
    p.add_argument("--format", choices=("csv", "json"), default="csv", help="output format")


def _params(args: argparse.Namespace) -> LinkParams:
    ghz = args.friis_frequency_ghz
    if not math.isfinite(ghz) or ghz <= 0:
        raise ValueError(f"--friis-frequency-ghz: must be a positive frequency, got {ghz}")
    return LinkParams(tx_power_dbm=args.tx_power_dbm, friis_frequency_hz=ghz * 1e9,
                      min_rssi_dbm=args.min_rssi_dbm)


def _emit(rows: list[dict[str, Any]], columns: list[str], fmt: str) -> None:
    if fmt == "json":
        json.dump(rows, sys.stdout, indent=1)
        sys.stdout.write("\n")
        return
    w = csv.writer(sys.stdout, lineterminator="\n")
    w.writerow(columns)
    for row in rows:
        w.writerow([row[c] for c in columns])


def _run_curve(args: argparse.Namespace) -> int:
    params = _params(args)
    pts = curve(params, distances(args.from_m, args.to_m, args.step_m), seconds=args.seconds,
                warmup_s=args.warmup_s, rate_manager=args.rate_manager,
                error_model=args.error_model, seed=args.seed,
                offered_load_mbps=args.offered_load_mbps, packet_bytes=args.packet_bytes,
                constant_mcs=args.constant_mcs)
    rows = [{"distance_m": round(p.distance_m, 6), "snr_db": round(p.snr_db, 3),
             "mean_mbps": round(p.mean_mbps, 3), "min_mbps": round(p.min_mbps, 3),
             "max_mbps": round(p.max_mbps, 3)} for p in pts]
    _emit(rows, ["distance_m", "snr_db", "mean_mbps", "min_mbps", "max_mbps"], args.format)
    return 0


def _run_step(args: argparse.Namespace) -> int:
    params = _params(args)
    rows = step(params, args.from_m, args.to_m, args.at_s, args.seconds, args.bin_s,
                rate_manager=args.rate_manager, error_model=args.error_model, seed=args.seed,
                offered_load_mbps=args.offered_load_mbps, packet_bytes=args.packet_bytes,
                constant_mcs=args.constant_mcs)
    out = [{"t_start_s": round(t, 6), "mbps": round(v, 3)} for t, v in rows]
    _emit(out, ["t_start_s", "mbps"], args.format)
    return 0


def register(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``radio`` command (``curve``, ``step``) to an argparse ``subparsers`` object.

    Each leaf parser sets ``args.func``, a callable taking the parsed arguments and returning
    the exit status. Bad values raise ``ValueError`` naming the flag or parameter.
    """
    radio = subparsers.add_parser(
        "radio", help="the 802.11n link model: static curves and step responses",
        description="Print the link model's throughput: a static curve over distance or the "
                    "response to a distance step. Link flags default to ns-3 3.44's values.")
    sub = radio.add_subparsers(dest="radio_command", metavar="{curve,step}")
    sub.required = True

    c = sub.add_parser("curve", help="static throughput per distance",
                       description="Per distance (a fresh link each), the SNR and the mean, min "
                                   "and max per-second throughput over the measured seconds.")
    c.add_argument("--from-m", type=float, default=25.0, help="first distance, m")
    c.add_argument("--to-m", type=float, default=1600.0, help="last distance, m (included)")
    c.add_argument("--step-m", type=float, default=25.0, help="distance step, m")
    c.add_argument("--seconds", type=int, default=10, help="measured 1-s bins")
    c.add_argument("--warmup-s", type=int, default=2,
                   help="seconds simulated before measuring (as the ns-3 harness)")
    _add_link_flags(c)
    c.set_defaults(func=_run_curve)

    s = sub.add_parser("step", help="throughput per bin around a distance step",
                       description="A link at --from-m until --at-s, then at --to-m; prints the "
                                   "throughput per --bin-s bin.")
    s.add_argument("--from-m", type=float, required=True, help="distance before the step, m")
    s.add_argument("--to-m", type=float, required=True, help="distance after the step, m")
    s.add_argument("--at-s", type=float, required=True, help="time of the step, s")
    s.add_argument("--seconds", type=float, required=True, help="simulated time in all, s")
    s.add_argument("--bin-s", type=float, default=0.1, help="width of a throughput bin, s")
    _add_link_flags(s)
    s.set_defaults(func=_run_step)
    return radio
