"""The flown-path record of an evaluation: what every link actually saw, so that another
simulator (the ns-3 replay, ``fgw-service replay``) can fly the same flights.

Owns the ``flights.json.gz`` format that ``fgw-service evaluate`` writes beside ``metrics.json``
(:func:`write_flights`, :func:`read_flights`) and the per-episode record
(:func:`flight_record`) built from the World's samples: every node's position and every link's
distance at each :data:`~fgw_service.world.SAMPLE_INTERVAL_S` sample. Sample ``k`` is the
position at the end of the ``k``-th interval, and the radio model runs each link over interval
``k`` at sample ``k``'s distance (:meth:`fgw_service.world.World.run_links`): a replay sets
sample ``k`` at ``t = k * sample_interval_s``.

Format (JSON, gzip-compressed)::

    {"format": "fgw-service flights v1", "scenario": str, "traffic": "per_link" | "relayed",
     "sample_interval_s": float, "decision_interval_s": float,
     "nodes": [{"name": str, "role": str}],                  # the Backhaul first, then the UAVs
     "links": [{"source": str, "sink": str, "offered_load_mbps": float,
                "settings": {radio key: value}}],           # each link's effective settings
     "balanced_nodes": [str],
     "flights": {method: [{"seed": int,
                            "positions_m": {node: [[x, y, z], ...]},  # the Backhaul: one point
                            "link_distances_m": [[d, ...], ...]}]}}   # per link, per sample
"""

from __future__ import annotations

import gzip
import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from fgw_service.atomic import atomic_write_bytes
from fgw_service.config import Scenario
from fgw_service.topology import Topology
from fgw_service.world import SAMPLE_INTERVAL_S

__all__ = ["FLIGHTS_FILE", "FORMAT", "flight_record", "read_flights", "write_flights"]

#: the file beside ``metrics.json``
FLIGHTS_FILE = "flights.json.gz"
FORMAT = "fgw-service flights v1"


def flight_record(topology: Topology, paths_m: Sequence[np.ndarray]) -> dict[str, Any]:
    """One episode's record from the World's flown paths, one array per decision of shape
    (samples, vehicles, 3) (``WorldStep.path_m``), in order."""
    path = np.concatenate([np.asarray(p, dtype=float) for p in paths_m], axis=0)
    positions = {topology.backhaul.name: [round(float(v), 3) for v in topology.backhaul_m]}
    for k, node in enumerate(topology.uavs):
        positions[node.name] = np.round(path[:, k, :], 3).tolist()
    distances = [np.round(d, 3).tolist() for d in topology.distances_along(path)]
    return {"positions_m": positions, "link_distances_m": distances}


def write_flights(
    out_dir: str | Path, scenario: Scenario, flights: Mapping[str, Sequence[dict[str, Any]]]
) -> Path:
    """Write ``out_dir/flights.json.gz``: ``flights`` maps each method to its episodes'
    records (:func:`flight_record` plus ``seed``)."""
    topo = Topology.from_scenario(scenario)
    doc = {
        "format": FORMAT,
        "scenario": scenario.name,
        "traffic": topo.traffic,
        "sample_interval_s": SAMPLE_INTERVAL_S,
        "decision_interval_s": scenario.episode.decision_interval_s,
        "nodes": [{"name": n.name, "role": str(n.role)} for n in (topo.backhaul, *topo.uavs)],
        "links": [
            {
                "source": link.source,
                "sink": link.sink,
                "offered_load_mbps": link.offered_load_mbps,
                "settings": link.settings.radio.model_dump(),
            }
            for link in topo.links
        ],
        "balanced_nodes": topo.balanced_nodes,
        "flights": {m: list(rs) for m, rs in flights.items()},
    }
    data = gzip.compress(json.dumps(doc, separators=(",", ":")).encode("utf-8"), mtime=0)
    return atomic_write_bytes(Path(out_dir) / FLIGHTS_FILE, data)


def read_flights(path: str | Path) -> dict[str, Any]:
    """Read a ``flights.json.gz`` (or the evaluation directory holding one); ValueError naming
    the file when it is not one."""
    p = Path(path)
    if p.is_dir():
        p = p / FLIGHTS_FILE
    try:
        doc = json.loads(gzip.decompress(p.read_bytes()).decode("utf-8"))
    except FileNotFoundError:
        raise ValueError(f"{p}: no such file (evaluate writes it beside metrics.json)") from None
    except (OSError, EOFError, ValueError) as exc:
        raise ValueError(f"{p}: not a gzip-compressed JSON flights record ({exc})") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise ValueError(f"{p}: format is not {FORMAT!r}")
    return doc
