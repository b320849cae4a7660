# Tests of the flown-path record evaluate writes beside metrics.json (fgw_service.policy.flights):
# what every link saw, sample by sample, so that ns-3 can replay the same flights.

from __future__ import annotations

import gzip
import json

import numpy as np
import pytest

from fgw_service.policy.evaluate import evaluate
from fgw_service.policy.flights import FLIGHTS_FILE, FORMAT, read_flights
from tests.policy.conftest import scenario


def test_evaluate_records_what_every_link_saw(tmp_path) -> None:
    s = scenario("asymmetric", length_s=25)
    metrics = evaluate(
        s, tmp_path, episodes=2, seed=3, flown_oracle=False, methods=["equal_snr"], figures=False
    )
    doc = read_flights(tmp_path)
    assert doc["format"] == FORMAT and doc["traffic"] == "per_link"
    assert [n["name"] for n in doc["nodes"]] == ["backhaul", "fgw", "fap"]
    assert [(lk["source"], lk["sink"]) for lk in doc["links"]] == [
        ("backhaul", "fgw"),
        ("fgw", "fap"),
    ]
    assert doc["links"][1]["settings"]["tx_power_dbm"] == pytest.approx(20.77)
    assert doc["links"][0]["settings"]["error_model"] == "yans"
    assert doc["balanced_nodes"] == ["fgw", "fap"]
    flights = doc["flights"]["equal_snr"]
    runs = metrics["runs"]["equal_snr"]
    assert [f["seed"] for f in flights] == [r["seed"] for r in runs] == [3, 4]
    for flight, run in zip(flights, runs, strict=True):
        assert "flight" not in run  # metrics.json keeps its size
        samples = round(25 / doc["sample_interval_s"])
        fgw = np.asarray(flight["positions_m"]["fgw"])
        assert fgw.shape == (samples, 3)
        per_decision = round(doc["decision_interval_s"] / doc["sample_interval_s"])
        # the sample ending each decision is where the run says the FGW was
        np.testing.assert_allclose(
            fgw[per_decision - 1 :: per_decision, :2], run["fgw_path_m"], atol=0.01
        )
        d = np.asarray(flight["link_distances_m"])
        assert d.shape == (2, samples)
        bh = np.asarray(flight["positions_m"]["backhaul"])
        np.testing.assert_allclose(d[0], np.linalg.norm(fgw - bh, axis=1), atol=0.01)
        fap = np.asarray(flight["positions_m"]["fap"])
        np.testing.assert_allclose(d[1], np.linalg.norm(fgw - fap, axis=1), atol=0.01)
        assert d[0, -1] == pytest.approx(
            np.linalg.norm(np.asarray(run["final_position_m"]) - bh[:2]), abs=0.1
        )
    # the FGW moved, so the record is not its start repeated
    assert np.ptp(np.asarray(flights[0]["positions_m"]["fgw"])[:, 0]) > 10


def test_read_flights_names_the_file_when_it_is_not_a_record(tmp_path) -> None:
    with pytest.raises(ValueError, match="no such file"):
        read_flights(tmp_path)
    (tmp_path / FLIGHTS_FILE).write_bytes(b"not gzip")
    with pytest.raises(ValueError, match="not a gzip"):
        read_flights(tmp_path)
    (tmp_path / FLIGHTS_FILE).write_bytes(gzip.compress(json.dumps({"format": "x"}).encode()))
    with pytest.raises(ValueError, match="format"):
        read_flights(tmp_path / FLIGHTS_FILE)
