"""The action shim: the 25 m grid, the runaway rule and the venue edge."""

from __future__ import annotations

import pytest

from fgw_service.policy.actions import Action, ActionShim, MoveOutcome


def test_actions_move_one_cell_on_the_venue_grid() -> None:
    shim = ActionShim(1000, 1000, step_m=25)
    assert shim.reset((503.0, 489.0)) == (500.0, 500.0)  # nearest grid cell
    expected = {
        Action.RIGHT: (525.0, 500.0),
        Action.LEFT: (475.0, 500.0),
        Action.UP: (500.0, 525.0),
        Action.DOWN: (500.0, 475.0),
    }
    for action, setpoint in expected.items():
        shim.reset((500.0, 500.0))
        result = shim.apply(action, (500.0, 500.0))
        assert result == (result.__class__(setpoint, MoveOutcome.MOVED))
    shim.reset((500.0, 500.0))
    assert shim.apply(Action.SAME, (500.0, 500.0)).outcome is MoveOutcome.STAYED
    assert shim.setpoint_m == (500.0, 500.0)


def test_runaway_rule_holds_a_setpoint_the_vehicle_cannot_follow() -> None:
    shim = ActionShim(1000, 1000, step_m=25, max_lead_m=50)
    shim.reset((500.0, 500.0))
    vehicle = (500.0, 500.0)  # a vehicle that has not moved at all
    outcomes = [shim.apply(Action.RIGHT, vehicle).outcome for _ in range(5)]
    assert outcomes == [MoveOutcome.MOVED, MoveOutcome.MOVED] + [MoveOutcome.HELD] * 3
    assert shim.setpoint_m == (550.0, 500.0)  # never more than 50 m ahead
    # once the vehicle catches up the moves resume
    assert shim.apply(Action.RIGHT, (540.0, 500.0)).outcome is MoveOutcome.MOVED
    # turning back towards the vehicle is always allowed
    assert shim.apply(Action.LEFT, (500.0, 500.0)).outcome is MoveOutcome.MOVED


def test_without_runaway_rule_setpoints_teleport_like_the_paper() -> None:
    shim = ActionShim(1000, 1000, step_m=25, max_lead_m=None)
    shim.reset((0.0, 0.0))
    for _ in range(10):
        shim.apply(Action.UP, (0.0, 0.0))
    assert shim.setpoint_m == (0.0, 250.0)


def test_venue_edge_blocks_moves_out_of_the_venue() -> None:
    shim = ActionShim(1000, 1000, step_m=25)
    shim.reset((1000.0, 0.0))
    assert shim.apply(Action.RIGHT, (1000.0, 0.0)).outcome is MoveOutcome.BLOCKED
    assert shim.apply(Action.DOWN, (1000.0, 0.0)).outcome is MoveOutcome.BLOCKED
    assert shim.setpoint_m == (1000.0, 0.0)
    assert shim.apply(Action.UP, (1000.0, 0.0)).setpoint_m == (1000.0, 25.0)
    shim.reset((-300.0, 2000.0))  # a vehicle outside the venue starts from the nearest cell
    assert shim.setpoint_m == (0.0, 1000.0)


def test_bad_input_names_the_argument() -> None:
    with pytest.raises(ValueError, match="step_m"):
        ActionShim(1000, 1000, step_m=0)
    with pytest.raises(ValueError, match="max_lead_m"):
        ActionShim(1000, 1000, step_m=25, max_lead_m=10)
    shim = ActionShim(1000, 1000)
    with pytest.raises(RuntimeError, match="reset"):
        shim.apply(Action.LEFT, (0.0, 0.0))
    shim.reset((0.0, 0.0))
    with pytest.raises(ValueError, match="action must be one of"):
        shim.apply(7, (0.0, 0.0))
    with pytest.raises(ValueError, match="position_m must be finite"):
        shim.apply(Action.LEFT, (float("nan"), 0.0))
