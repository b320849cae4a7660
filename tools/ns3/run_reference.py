#!/usr/bin/env python3
"""Build the ns-3 reference program if needed and produce the reference CSVs.

The CSVs under ``tests/data/ns3/`` were made by this script; each one records, in its ``#``
header, the exact command line of ``ns3-reference`` that wrote it. ns-3 is never a dependency of
fgw-service: it lives in a venv of its own (``python3 -m venv V && V/bin/pip install ns3``), whose
interpreter this script is given with ``--python`` or ``NS3_PYTHON``.

Usage::

    python tools/ns3/run_reference.py --python /tmp/ns3venv/bin/python            # every job
    python tools/ns3/run_reference.py --list                                       # names only
    python tools/ns3/run_reference.py --only curve_default step_improve_20dbm_2412 # a subset
    python tools/ns3/run_reference.py --out-dir /tmp/ns3out                        # elsewhere

Runs one ns-3 process at a time (ns-3 is single-threaded; the machine is shared). Standard
library only.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent.parent
DEFAULT_OUT = REPO / "tests" / "data" / "ns3"
DEFAULT_PYTHON = "/tmp/ns3venv/bin/python"


@dataclass(frozen=True)
class Job:
    """One invocation of the reference program that writes one file.

    Attributes:
        name: file stem of the output (``<name>.csv``, or ``<name>.txt`` / ``.json``).
        args: arguments of ``ns3-reference`` other than ``--out``.
        what: one line saying what the file is for.
        stdout: if true the program's stdout is the output (facts, speed) instead of ``--out``.
    """

    name: str
    args: tuple[str, ...]
    what: str
    stdout: bool = False

    @property
    def filename(self) -> str:
        """Output file name inside the output directory."""
        if not self.stdout:
            return f"{self.name}.csv"
        return f"{self.name}.txt"


def _curve(name: str, what: str, *args: str) -> Job:
    return Job(name, ("--mode=curve", *args), what)


def _paper_sweep(name: str, runs: int, what: str) -> Job:
    """The paper's preliminary sweep (configs/sweep.yaml) at its settings, ``runs`` runs."""
    return Job(name, ("--mode=sweep", "--minRssiDbm=none", "--errorModel=yans",
                      "--backhaul=0,0", "--fap1=1000,1000", "--sweepStart=25,25",
                      "--sweepStep=25,25", "--sweepSteps=39", "--dwellS=1", f"--runs={runs}"),
               what)


# Transmit power / propagation-frequency / preamble-threshold grid. 2.412e9 is channel 1's centre
# frequency (what a user who "uses channel 1" expects Friis to use); 5.15e9 is the default of
# FriisPropagationLossModel::Frequency in ns-3 3.44.
JOBS: tuple[Job, ...] = (
    Job("ns3_defaults", ("--mode=facts",), "ns-3 3.44 attribute defaults and built-device values",
        stdout=True),
    Job("per_tables", ("--mode=per", "--snrFromDb=-5", "--snrToDb=35", "--snrStepDb=0.5",
                       "--sizes=32,1200,1466"),
        "ns-3's TableBased and Yans PER per HT MCS, chunk size and SNR (the models alone)"),
    Job("aggregation_constant_mcs", ("--mode=aggregation", "--warmupS=1", "--seconds=3"),
        "MPDUs per A-MPDU and goodput at each constant HT MCS on a loss-free 10 m link"),
    _curve("curve_default", "pure ns-3 defaults: 16.0206 dBm, Friis at 5.15 GHz, MinimumRssi -82"),
    _curve("curve_yans_default", "as curve_default with YansErrorRateModel", "--errorModel=yans"),
    _curve("curve_10dbm_5150_rssi82", "10 dBm, Friis 5.15 GHz, MinimumRssi -82",
           "--txPowerDbm=10"),
    _curve("curve_20dbm_5150_rssi82", "20 dBm, Friis 5.15 GHz, MinimumRssi -82",
           "--txPowerDbm=20"),
    _curve("curve_25dbm_5150_rssi82", "25 dBm, Friis 5.15 GHz, MinimumRssi -82",
           "--txPowerDbm=25"),
    _curve("curve_30dbm_5150_rssi82", "30 dBm, Friis 5.15 GHz, MinimumRssi -82",
           "--txPowerDbm=30"),
    _curve("curve_16dbm_2412_rssi82", "16.0206 dBm, Friis 2.412 GHz, MinimumRssi -82",
           "--friisFrequencyHz=2.412e9"),
    _curve("curve_16dbm_2412_nopd", "16.0206 dBm, Friis 2.412 GHz, preamble detection off",
           "--friisFrequencyHz=2.412e9", "--minRssiDbm=none"),
    _curve("curve_10dbm_2412_rssi82", "10 dBm, Friis 2.412 GHz, MinimumRssi -82",
           "--txPowerDbm=10", "--friisFrequencyHz=2.412e9"),
    _curve("curve_20dbm_2412_rssi82", "20 dBm, Friis 2.412 GHz, MinimumRssi -82",
           "--txPowerDbm=20", "--friisFrequencyHz=2.412e9"),
    _curve("curve_20dbm_2412_nopd", "20 dBm, Friis 2.412 GHz, preamble detection off",
           "--txPowerDbm=20", "--friisFrequencyHz=2.412e9", "--minRssiDbm=none"),
    _curve("curve_yans_16dbm_2412_nopd", "as curve_16dbm_2412_nopd with YansErrorRateModel",
           "--friisFrequencyHz=2.412e9", "--minRssiDbm=none", "--errorModel=yans"),
    # One distance of curve_yans_16dbm_2412_nopd run 80 times (RngRun 1..80; the step mode with
    # no step): at 950 m Minstrel-HT settles on MCS 3 or MCS 2, and the curve's single run
    # (RngRun 1) is one of the few on MCS 2 (docs/radio.md, "Notes on the exceptions").
    Job("static_yans_16dbm_2412_nopd_950m_80runs",
        ("--mode=step", "--friisFrequencyHz=2.412e9", "--minRssiDbm=none", "--errorModel=yans",
         "--fromM=950", "--toM=950", "--atS=2", "--seconds=12", "--binS=1", "--runs=80"),
        "as curve_yans_16dbm_2412_nopd at 950 m only, 80 runs (no step: a static link; "
        "warm-up 2 s, then 10 one-second bins as the curve)"),
    _curve("curve_ideal_16dbm_2412_nopd", "as curve_16dbm_2412_nopd with IdealWifiManager",
           "--friisFrequencyHz=2.412e9", "--minRssiDbm=none", "--rateManager=ideal"),
    _curve("curve_ideal_default", "as curve_default with IdealWifiManager",
           "--rateManager=ideal"),
    # The paper's settings as deduced in docs/radio.md: Friis at ns-3's 5.15 GHz, no preamble
    # detection cliff, YansErrorRateModel; Backhaul 16.0206 dBm, FGW 20.77 dBm (asymmetric).
    _curve("curve_16dbm_5150_nopd", "16.0206 dBm, Friis 5.15 GHz, preamble detection off",
           "--minRssiDbm=none"),
    _curve("curve_yans_16dbm_5150_nopd", "paper settings: 16.0206 dBm, 5.15 GHz, no PD, Yans",
           "--minRssiDbm=none", "--errorModel=yans"),
    _curve("curve_yans_20.77dbm_5150_nopd", "paper settings, asymmetric FGW: 20.77 dBm, 5.15 GHz, "
           "no PD, Yans", "--txPowerDbm=20.77", "--minRssiDbm=none", "--errorModel=yans"),
    Job("step_improve_yans_16dbm_5150_nopd",
        ("--mode=step", "--minRssiDbm=none", "--errorModel=yans", "--fromM=950", "--toM=550",
         "--atS=10", "--seconds=30", "--binS=0.1", "--runs=5"),
        "paper settings: step 950 m -> 550 m at t=10 s (MCS 1 -> MCS 2 region), 5 runs"),
    Job("step_degrade_yans_16dbm_5150_nopd",
        ("--mode=step", "--minRssiDbm=none", "--errorModel=yans", "--fromM=350", "--toM=950",
         "--atS=10", "--seconds=30", "--binS=0.1", "--runs=5"),
        "paper settings: step 350 m -> 950 m at t=10 s, 5 runs"),
    # Minstrel-HT's rate memory on flown distances (the policy's problem): the Backhaul -> FGW
    # link of the asymmetric scenario flown at 10 m/s (the flight model's cruise speed), and the
    # FGW -> FAP link at 20.77 dBm; 20 runs each, so that lock-in frequencies can be compared.
    Job("step_707_530_yans_nopd_20runs",
        ("--mode=step", "--minRssiDbm=none", "--errorModel=yans", "--fromM=707", "--toM=530",
         "--atS=5", "--seconds=30", "--binS=1", "--runs=20"),
        "paper settings: step 707 m -> 530 m at t=5 s (the asymmetric FGW's start to its balance "
        "point), 20 runs"),
    Job("step_improve_yans_16dbm_5150_nopd_20runs",
        ("--mode=step", "--minRssiDbm=none", "--errorModel=yans", "--fromM=950", "--toM=550",
         "--atS=10", "--seconds=30", "--binS=1", "--runs=20"),
        "paper settings: step 950 m -> 550 m at t=10 s, 20 runs"),
    Job("step_improve_yans_16dbm_5150_nopd_runs21-60",
        ("--mode=step", "--minRssiDbm=none", "--errorModel=yans", "--fromM=950", "--toM=550",
         "--atS=10", "--seconds=30", "--binS=1", "--run=21", "--runs=40"),
        "paper settings: step 950 m -> 550 m at t=10 s, RngRun 21-60 (with the 20-run file: "
        "60 runs of the lock share)"),
    Job("path_707_520_yans_nopd",
        ("--mode=step", "--minRssiDbm=none", "--errorModel=yans", "--path=0:707,5:707,23.7:520",
         "--seconds=45", "--binS=1", "--runs=20"),
        "paper settings: 707 m -> 520 m flown at 10 m/s from t=5 s (the Backhaul link of an FGW "
        "flying from its start to the oracle cell), 20 runs"),
    Job("path_707_200_520_yans_nopd",
        ("--mode=step", "--minRssiDbm=none", "--errorModel=yans",
         "--path=0:707,5:707,55.7:200,87.7:520", "--seconds=110", "--binS=1", "--runs=20"),
        "paper settings: 707 m -> 200 m -> 520 m at 10 m/s (overshoot towards the Backhaul and "
        "back), 20 runs"),
    Job("path_707_906_yans_20.77dbm_nopd",
        ("--mode=step", "--txPowerDbm=20.77", "--minRssiDbm=none", "--errorModel=yans",
         "--path=0:707,5:707,24.9:906", "--seconds=45", "--binS=1", "--runs=20"),
        "paper settings, FGW -> FAP at 20.77 dBm: 707 m -> 906 m at 10 m/s from t=5 s, 20 runs"),
    Job("relay_yans_16dbm_5150_nopd",
        ("--mode=relay", "--minRssiDbm=none", "--errorModel=yans",
         "--fgw=25,25;200,500;350,500;500,500;667,500;800,500;500,250",
         "--warmupS=2", "--seconds=10"),
        "paper settings: two-FAP relay (Backhaul (0,500), FAPs (1000,1000), (1000,0)), all "
        "16.0206 dBm"),
    # Issue 18: the FGW at (25, 25) of relay_yans_16dbm_5150_nopd (its FAP hops 1379 m and 975 m
    # long, in the band where a link can die), run 40 times.
    Job("relay_yans_16dbm_5150_nopd_fgw25_40runs",
        ("--mode=relay", "--minRssiDbm=none", "--errorModel=yans", "--fgw=25,25",
         "--warmupS=2", "--seconds=10", "--runs=40"),
        "as relay_yans_16dbm_5150_nopd with the FGW at (25,25) only, RngRun 1-40"),
    Job("relay_yans_16dbm_5150_nopd_band_40runs",
        ("--mode=relay", "--minRssiDbm=none", "--errorModel=yans", "--fgw=200,500;500,250",
         "--warmupS=2", "--seconds=10", "--runs=40"),
        "as relay_yans_16dbm_5150_nopd with the FGW at (200,500) and (500,250) only (FAP hops "
        "943 m and 901 m), RngRun 1-40"),
    Job("relay_chain_yans_16_20.77dbm_5150_nopd",
        ("--mode=relay", "--minRssiDbm=none", "--errorModel=yans", "--txPowerDbm=20.77",
         "--backhaulTxPowerDbm=16.0206", "--backhaul=0,0", "--fap1=1000,1000", "--fap2=none",
         "--fgw=250,250;350,350;400,400;450,450;500,500;550,550;519.6,180.4",
         "--warmupS=2", "--seconds=10"),
        "paper settings: asymmetric chain, Backhaul (0,0) 16.0206 dBm, FGW 20.77 dBm, FAP "
        "(1000,1000); (519.6,180.4) is 550 m / 950 m"),
    _paper_sweep("sweep_yans_16dbm_5150_nopd", 5,
                 "paper settings: the preliminary sweep, FGW (25,25) -> (975,975) 25 m per "
                 "second, Backhaul->FGW and FGW->FAP links, 5 runs"),
    # Issue 18: links that die at marginal SNR and stay dead. Paper settings, one static distance
    # per file from 950 m to 1400 m every 50 m, 20 runs of 30 s (the level of a run is its last
    # 10 s; a run is dead when those carried nothing), and the approach 1379 m -> 500 m at
    # 10 m/s after 10 s at 1379 m, 20 runs.
    *(Job(f"static_yans_16dbm_5150_nopd_{d}m_20runs",
          ("--mode=step", "--minRssiDbm=none", "--errorModel=yans", f"--fromM={d}",
           f"--toM={d}", "--atS=20", "--seconds=30", "--binS=1", "--runs=20"),
          f"paper settings: a static link at {d} m, 20 runs of 30 s (no step; level = the "
          "last 10 s)") for d in range(950, 1401, 50)),
    Job("path_1379_500_yans_nopd",
        ("--mode=step", "--minRssiDbm=none", "--errorModel=yans",
         "--path=0:1379,10:1379,97.9:500", "--seconds=120", "--binS=1", "--runs=20"),
        "paper settings: 1379 m for 10 s, then flown to 500 m at 10 m/s (does a dead link "
        "come back?), 20 runs"),
    # Issue 18, the default BlockAckReq rule: curve points in the band where a link can die,
    # whose one ns-3 run (RngRun 1) says little about the mean, run 40 times at the curve's
    # settings and timing (warm-up 2 s, then 10 one-second bins); RngRun 1 is the curve's run.
    *(Job(f"static_{stem}_{d}m_40runs",
          ("--mode=step", *flags, f"--fromM={d}", f"--toM={d}", "--atS=2", "--seconds=12",
           "--binS=1", "--runs=40"),
          f"as curve_{stem} at {d} m only, RngRun 1-40 (does the link die?)")
      for stem, flags, ds in (
          ("16dbm_5150_nopd", ("--minRssiDbm=none",), (775, 900, 925, 975, 1000)),
          ("yans_16dbm_5150_nopd", ("--minRssiDbm=none", "--errorModel=yans"), (900, 950)),
          ("yans_20.77dbm_5150_nopd", ("--txPowerDbm=20.77", "--minRssiDbm=none",
                                       "--errorModel=yans"), (1500, 1525, 1550, 1600)))
      for d in ds),
    _paper_sweep("sweep_yans_16dbm_5150_nopd_20runs", 20,
                 "paper settings: the preliminary sweep as sweep_yans_16dbm_5150_nopd, 20 runs "
                 "(does the FAP link die at its 1379 m start?)"),
    Job("step_improve_20dbm_2412", ("--mode=step", "--txPowerDbm=20", "--friisFrequencyHz=2.412e9",
                                    "--fromM=900", "--toM=300", "--atS=10", "--seconds=25",
                                    "--binS=0.1", "--runs=5"),
        "step 900 m -> 300 m at t=10 s, 20 dBm, Friis 2.412 GHz, MinimumRssi -82, 5 runs"),
    Job("step_improve_900_400_20dbm_2412_20runs",
        ("--mode=step", "--txPowerDbm=20", "--friisFrequencyHz=2.412e9", "--fromM=900",
         "--toM=400", "--atS=10", "--seconds=25", "--binS=0.1", "--runs=20"),
        "step 900 m -> 400 m at t=10 s (MCS 4 -> MCS 7), 20 dBm, Friis 2.412 GHz, MinimumRssi "
        "-82, 20 runs (the median time to 90 %)"),
    Job("step_degrade_20dbm_2412", ("--mode=step", "--txPowerDbm=20", "--friisFrequencyHz=2.412e9",
                                    "--fromM=300", "--toM=900", "--atS=10", "--seconds=25",
                                    "--binS=0.1", "--runs=5"),
        "step 300 m -> 900 m at t=10 s, 20 dBm, Friis 2.412 GHz, MinimumRssi -82, 5 runs"),
    Job("step_improve_default", ("--mode=step", "--fromM=300", "--toM=100", "--atS=10",
                                 "--seconds=25", "--binS=0.1", "--runs=5"),
        "step 300 m -> 100 m at t=10 s, pure ns-3 defaults, 5 runs"),
    Job("step_degrade_default", ("--mode=step", "--fromM=100", "--toM=300", "--atS=10",
                                 "--seconds=25", "--binS=0.1", "--runs=5"),
        "step 100 m -> 300 m at t=10 s, pure ns-3 defaults, 5 runs"),
    Job("relay_20dbm_2412_rssi82", ("--mode=relay", "--txPowerDbm=20", "--friisFrequencyHz=2.412e9",
                                    "--fgw=25,25;200,500;400,500;500,500;667,500;800,500;500,250",
                                    "--warmupS=2", "--seconds=10"),
        "two-FAP relay (Backhaul (0,500), FAPs (1000,1000), (1000,0)), 20 dBm, Friis 2.412 GHz"),
    Job("relay_chain_16_20dbm_2412_rssi82",
        ("--mode=relay", "--txPowerDbm=20", "--backhaulTxPowerDbm=16.0206",
         "--friisFrequencyHz=2.412e9", "--backhaul=0,0", "--fap1=1000,1000", "--fap2=none",
         "--fgw=250,250;300,300;350,350;400,400;450,450;500,500;550,550;600,600",
         "--warmupS=2", "--seconds=10"),
        "asymmetric chain Backhaul (0,0) 16.0206 dBm -> FGW (diagonal) 20 dBm -> FAP (1000,1000)"),
    Job("speed", ("--mode=speed", "--distances=50,300,800,1500", "--seconds=20",
                  "--txPowerDbm=20", "--friisFrequencyHz=2.412e9", "--minRssiDbm=none"),
        "ns-3 speed: link-seconds per wall-second, busy short link and long links", stdout=True),
)


def find_binary(python: str, rebuild: bool) -> Path:
    """Return the reference program, building it with build.sh when missing or asked to."""
    build_dir = Path(os.environ.get("NS3_BUILD_DIR", HERE / "build"))
    binary = build_dir / "ns3-reference"
    source = HERE / "ns3_reference.cc"
    stale = binary.exists() and binary.stat().st_mtime < source.stat().st_mtime
    if rebuild or stale or not binary.exists():
        subprocess.run(["bash", str(HERE / "build.sh"), python], check=True)
    return binary


def run_job(binary: Path, job: Job, out_dir: Path) -> float:
    """Run one job (from the repository root, so headers show relative paths); return wall s."""
    out = out_dir / job.filename
    rel_binary = os.path.relpath(binary, REPO)
    rel_out = os.path.relpath(out, REPO)
    cmd = [rel_binary, *job.args]
    start = time.monotonic()
    load_before = " ".join(f"{x:.2f}" for x in os.getloadavg())
    if job.stdout:
        result = subprocess.run(cmd, cwd=REPO, check=True, capture_output=True, text=True)
        tmp = out.with_suffix(out.suffix + ".tmp")
        load = " ".join(f"{x:.2f}" for x in os.getloadavg())
        tmp.write_text(f"# command: {' '.join(cmd)}\n# {job.what}\n"
                       f"# load average before/after (1, 5, 15 min): {load_before} / {load}; "
                       f"{os.cpu_count()} CPUs\n{result.stdout}")
        tmp.replace(out)
    else:
        tmp_rel = rel_out + ".tmp"
        subprocess.run([*cmd, f"--out={tmp_rel}"], cwd=REPO, check=True,
                       stderr=subprocess.DEVNULL)
        # The header records --out=<file>.tmp; rewrite it to the final name before the rename.
        tmp_path = REPO / tmp_rel
        text = tmp_path.read_text().replace(f"--out={tmp_rel}", f"--out={rel_out}", 1)
        tmp_path.write_text(text)
        tmp_path.replace(out)
    return time.monotonic() - start


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point; returns the exit status."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--python", default=os.environ.get("NS3_PYTHON", DEFAULT_PYTHON),
                        help="interpreter of the venv holding `pip install ns3` "
                             "(default: $NS3_PYTHON or /tmp/ns3venv/bin/python)")
    parser.add_argument("--out-dir", type=Path, default=DEFAULT_OUT,
                        help="where to write (default: tests/data/ns3)")
    parser.add_argument("--only", nargs="+", metavar="NAME", help="run only these jobs")
    parser.add_argument("--list", action="store_true", help="list the jobs and exit")
    parser.add_argument("--rebuild", action="store_true", help="rebuild the program first")
    args = parser.parse_args(argv)

    names = {job.name for job in JOBS}
    if args.list:
        for job in JOBS:
            print(f"{job.filename:40s} {job.what}")
        return 0
    if args.only:
        unknown = sorted(set(args.only) - names)
        if unknown:
            print(f"run_reference.py: --only: unknown job(s) {', '.join(unknown)}", file=sys.stderr)
            return 2
    jobs = [job for job in JOBS if not args.only or job.name in args.only]
    try:
        binary = find_binary(args.python, args.rebuild)
    except subprocess.CalledProcessError as exc:
        print(f"run_reference.py: build failed ({exc})", file=sys.stderr)
        return 2
    args.out_dir.mkdir(parents=True, exist_ok=True)
    for job in jobs:
        wall = run_job(binary, job, args.out_dir)
        print(f"{job.filename:40s} {wall:7.1f} s  {job.what}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
