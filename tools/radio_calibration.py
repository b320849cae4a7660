#!/usr/bin/env python3
"""The radio model's agreement report against ns-3: the Markdown tables and figures of
``docs/radio.md``.

Runs every reference CSV of a directory through ``fgw_service.radio.calibration`` (which owns
the comparisons the tests assert on) and prints the tables; ``--plot DIR`` also draws the model
against ns-3 (matplotlib).

Usage: ``python tools/radio_calibration.py tests/data/ns3 [--plot docs/figures]``
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np  # noqa: E402

from fgw_service.policy.replay import fisher_exact  # noqa: E402
from fgw_service.radio.calibration import (  # noqa: E402
    DEAD_MBPS,
    compare_curve,
    compare_static,
    compare_step,
    find_references,
    step_args,
    tolerance_mbps,
    wilson_interval,
)
from fgw_service.radio.sweep import step  # noqa: E402


def markdown_table(directory: Path) -> str:
    """The agreement table for every reference in ``directory``, as Markdown."""
    lines = ["| reference | settings | distances | max abs error of the mean (Mbit/s) | "
             "within target | notes (m) |", "| --- | --- | --- | --- | --- | --- |"]
    step_lines = ["| reference | ns-3 t90 (s) | model t90 (s) | ratio | ns-3 level | "
                  "model level | within x1.5 |", "| --- | --- | --- | --- | --- | --- | --- |"]
    static_lines = ["| reference | distance | ns-3 runs | ns-3 mean (Mbit/s) | model mean, 100 "
                    "runs | within target | every ns-3 outcome in the model | ns-3 dead "
                    "(95 % interval) | model dead | Fisher p |",
                    "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for ref in find_references(directory):
        p = ref.params
        rssi = "off" if p.min_rssi_dbm is None else f"{p.min_rssi_dbm:g} dBm"
        settings = (f"{p.tx_power_dbm:g} dBm, Friis {p.friis_frequency_hz / 1e9:g} GHz, "
                    f"RSSI {rssi}, {ref.rate_manager}, {ref.error_model}")
        if ref.kind == "curve":
            ag = compare_curve(ref)
            n_ok = len(ag.distances_m) - len(ag.failures)
            notes = []
            if ag.mode_matches:
                notes.append("bimodal: " + ", ".join(f"{x:g}" for x in ag.mode_matches))
            if ag.stalled:
                notes.append("ns-3 stalled: " + ", ".join(f"{x:g}" for x in ag.stalled))
            if ag.failures:
                notes.append("outside: " + ", ".join(f"{x:g}" for x in ag.failures))
            lines.append(f"| {ag.name} | {settings} | {ag.distances_m[0]:g}-"
                         f"{ag.distances_m[-1]:g} m | {ag.max_abs_error_mbps:.2f} | "
                         f"{n_ok}/{len(ag.distances_m)} | {'; '.join(notes)} |")
        elif ref.kind == "static":
            sa = compare_static(ref)
            n, m = len(sa.ns3_levels_mbps), len(sa.model_levels_mbps)
            nd = sum(v < DEAD_MBPS for v in sa.ns3_levels_mbps)
            md = sum(v < DEAD_MBPS for v in sa.model_levels_mbps)
            lo, hi = wilson_interval(nd, n)
            static_lines.append(f"| {sa.name} | {sa.distance_m:g} m | {n} | "
                                f"{sa.ns3_mean_mbps:.2f} | {sa.model_mean_mbps:.2f} | "
                                f"{'yes' if sa.ok else 'no'} | "
                                f"{'yes' if sa.outcomes_ok else 'no'} | "
                                f"{nd}/{n} ({lo:.2f}-{hi:.2f}) | {md / m:.2f} | "
                                f"{fisher_exact(nd, n - nd, md, m - md):.2f} |")
        else:
            st = compare_step(ref)
            step_lines.append(f"| {st.name} | {st.ns3_time_s:.1f} | {st.model_time_s:.1f} | "
                              f"{st.ratio:.2f} | {st.ns3_level_mbps:.1f} | "
                              f"{st.model_level_mbps:.1f} | {'yes' if st.ok else 'no'} |")
    out = "\n".join(lines)
    if len(step_lines) > 2:
        out += "\n\n" + "\n".join(step_lines)
    if len(static_lines) > 2:
        out += "\n\n" + "\n".join(static_lines)
    return out


def plot_curves(directory: Path, out_png: Path) -> Path:
    """Figure: model (mean of 5 seeds) against ns-3 for every curve reference; atomic write."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    refs = [r for r in find_references(directory) if r.kind == "curve"]
    n = len(refs)
    cols = 3
    rows_n = max(1, (n + cols - 1) // cols)
    fig, axes = plt.subplots(rows_n, cols, figsize=(4.2 * cols, 3.0 * rows_n), squeeze=False)
    for ax, ref in zip(axes.flat, refs, strict=False):
        ag = compare_curve(ref, extra_runs=0)
        tol = [tolerance_mbps(v) for v in ag.ns3_mbps]
        lo = [v - t for v, t in zip(ag.ns3_mbps, tol, strict=True)]
        hi = [v + t for v, t in zip(ag.ns3_mbps, tol, strict=True)]
        ax.fill_between(ag.distances_m, lo, hi, color="0.85", label="target band")
        ax.plot(ag.distances_m, ag.ns3_mbps, "k.-", lw=1, label="ns-3 3.44")
        ax.plot(ag.distances_m, ag.model_mbps, "r-", lw=1.2, label="model")
        ax.set_title(ref.path.stem, fontsize=8)
        ax.set_xlabel("distance (m)", fontsize=8)
        ax.set_ylabel("Mbit/s", fontsize=8)
        ax.tick_params(labelsize=7)
    for ax in list(axes.flat)[n:]:
        ax.axis("off")
    axes.flat[0].legend(fontsize=7)
    fig.tight_layout()
    out_png.parent.mkdir(parents=True, exist_ok=True)
    tmp = out_png.with_name(out_png.stem + ".tmp.png")
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    tmp.replace(out_png)
    return out_png


def plot_steps(directory: Path, out_png: Path) -> Path | None:
    """Figure: model (mean of 5 seeds) against ns-3 for every step reference; atomic write."""
    refs = [r for r in find_references(directory) if r.kind == "step"]
    if not refs:
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(refs), figsize=(4.2 * len(refs), 3.0), squeeze=False)
    for ax, ref in zip(axes.flat, refs, strict=True):
        a = step_args(ref)
        acc = None
        for k in range(5):
            rows = step(ref.params, a["from_m"], a["to_m"], a["at_s"], a["seconds"],
                        a.get("bin_s", 0.1), rate_manager=ref.rate_manager,
                        error_model=ref.error_model, seed=1 + k)
            v = np.array([x for _, x in rows])
            acc = v if acc is None else acc + v
        assert acc is not None
        ax.plot([r["t_start_s"] for r in ref.rows], [r["mbps"] for r in ref.rows], "k-",
                lw=1, label="ns-3 3.44 (5 runs)")
        ax.plot([t for t, _ in rows], acc / 5, "r-", lw=1, label="model (5 seeds)")
        ax.axvline(a["at_s"], color="0.6", lw=0.8)
        ax.set_title(ref.path.stem, fontsize=8)
        ax.set_xlabel("t (s)", fontsize=8)
        ax.set_ylabel("Mbit/s", fontsize=8)
        ax.tick_params(labelsize=7)
    axes.flat[0].legend(fontsize=7)
    fig.tight_layout()
    tmp = out_png.with_name(out_png.stem + ".tmp.png")
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    tmp.replace(out_png)
    return out_png


def main(argv: list[str] | None = None) -> int:
    """Print the agreement table; ``--plot DIR`` also writes the figures into DIR."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("references", type=Path,
                    help="directory of ns-3 reference CSVs (the project's: tests/data/ns3)")
    ap.add_argument("--plot", type=Path, metavar="DIR",
                    help="also write radio_curves.png and radio_steps.png into DIR")
    args = ap.parse_args(argv)
    if not args.references.is_dir():
        ap.error(f"references: {args.references} is not a directory")
    print(markdown_table(args.references))
    if args.plot is not None:
        print(plot_curves(args.references, args.plot / "radio_curves.png"))
        print(plot_steps(args.references, args.plot / "radio_steps.png"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
