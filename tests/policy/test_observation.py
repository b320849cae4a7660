"""The observation layout and its normalisation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fgw_service.policy.observation import ObservationBuilder


def test_single_fap_layout_with_throughput() -> None:
    b = ObservationBuilder(1000, 1000, n_faps=1, include_throughput=True, throughput_scale_mbps=70)
    vec, raw = b.build((300, 400), (0, 0), [(1000, 1000)], [35.0, 7.0])
    assert b.names == ["x", "y", "d_backhaul", "d_fap1", "t_backhaul_fgw", "t_fgw_fap1"]
    assert vec.dtype == np.float32 and vec.shape == (b.size,) == (6,)
    diag = math.hypot(1000, 1000)
    expected = [0.3, 0.4, 500 / diag, math.hypot(700, 600) / diag, 0.5, 0.1]
    np.testing.assert_allclose(vec, expected, rtol=1e-6)
    assert raw.distances_m[0] == pytest.approx(500.0)
    assert raw.as_dict()["throughputs_mbps"] == [35.0, 7.0]


def test_two_faps_have_distances_but_no_throughput() -> None:
    b = ObservationBuilder(1000, 1000, n_faps=2, include_throughput=False)
    vec, raw = b.build((25, 25), (0, 500), [(1000, 1000), (1000, 0)])
    assert b.names == ["x", "y", "d_backhaul", "d_fap1", "d_fap2"]
    assert vec.shape == (5,) and raw.throughputs_mbps is None


def test_inputs_are_checked() -> None:
    b = ObservationBuilder(1000, 1000, n_faps=1, include_throughput=True)
    with pytest.raises(ValueError, match="throughputs_mbps"):
        b.build((0, 0), (0, 0), [(1, 1)], None)
    with pytest.raises(ValueError, match="fap_xy_m must hold 1"):
        b.build((0, 0), (0, 0), [(1, 1), (2, 2)], [1.0, 1.0])
    with pytest.raises(ValueError, match="fgw_xy_m must be finite"):
        b.build((math.nan, 0), (0, 0), [(1, 1)], [1.0, 1.0])
    with pytest.raises(ValueError, match="n_faps"):
        ObservationBuilder(1000, 1000, n_faps=0, include_throughput=False)


def test_values_far_outside_are_clipped_to_the_space() -> None:
    b = ObservationBuilder(100, 100, n_faps=1, include_throughput=True, throughput_scale_mbps=10)
    vec, _ = b.build((500, -500), (0, 0), [(0, 0)], [100.0, 0.0])
    assert vec.max() <= 2.0 and vec.min() >= -1.0


def test_setpoint_lead_is_observed_when_asked() -> None:
    b = ObservationBuilder(1000, 1000, n_faps=1, include_throughput=False, setpoint_lead_m=50)
    vec, raw = b.build((500, 500), (0, 0), [(1000, 1000)], None, setpoint_m=(525, 450))
    assert b.names[-2:] == ["lead_x", "lead_y"] and vec.shape == (6,)
    np.testing.assert_allclose(vec[-2:], [0.5, -1.0])
    assert raw.as_dict()["setpoint_m"] == [525.0, 450.0]
    with pytest.raises(ValueError, match="setpoint_m is needed"):
        b.build((500, 500), (0, 0), [(1000, 1000)], None)
