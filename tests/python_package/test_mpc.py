"""One solve of the closed loop's MPC from Python: the plan, status and statistics as arrays and
a dict, on cases whose answer is known: holding the lane at its speed needs no input, a
reference in the next lane ends there, a slower car ahead makes it brake."""
import numpy as np
import pytest

import safelane

STATE_AT_SPEED = [0.0, 0.0, 0.0, 25.0, 0.0, 0.0]  # x, y, heading, vx, vy, yaw rate
# The closed loop's Ipopt stops at its acceptable level (optimality 1e-3, ClosedLoopMpcSettings):
# inputs within ~1e-3 of the optimum's.
INPUT_TOL = 1e-3


def test_holding_the_lane_at_its_speed_needs_no_input():
    mpc = safelane.Mpc()
    r = mpc.solve(STATE_AT_SPEED, t0_s=2.0, speed_mps=25.0, start="cold")
    assert r["solved"] and r["fallback"] == "none"
    n = mpc.horizon_steps
    assert r["states"].shape == (n + 1, 6) and r["inputs"].shape == (n, 2)
    np.testing.assert_allclose(r["times_s"], 2.0 + np.arange(n + 1) * mpc.step_s, atol=1e-12)
    np.testing.assert_allclose(r["first_input"], (0.0, 0.0), atol=INPUT_TOL)
    np.testing.assert_allclose(r["states"][:, 1], 0.0, atol=1e-3)
    # 25 m/s for 4 s.
    assert r["states"][-1, 0] == pytest.approx(25.0 * n * mpc.step_s, rel=1e-3)
    assert mpc.state_names[:2] == ["x_m", "y_m"]
    warm = mpc.solve(STATE_AT_SPEED, t0_s=2.1, speed_mps=25.0)
    assert warm["warm_started"] and warm["iterations"] <= r["iterations"]


def test_a_reference_in_the_next_lane_ends_there():
    r = safelane.Mpc().solve(STATE_AT_SPEED, lane_center_y_m=3.75, start="cold")
    assert r["solved"]
    assert r["first_input"][0] > 0.0  # steering to the left (+y)
    assert r["states"][-1, 1] == pytest.approx(3.75, abs=0.05)


def test_a_slower_car_ahead_makes_it_brake():
    # A car 30 m ahead at 15 m/s, forecast by the library's cv on the MPC's grid.
    t = np.arange(-3.0, 0.01, 0.2)
    scene = safelane.Scene(0.0, [np.column_stack([t, 30 + 15 * t, 0 * t, 0 * t, 0 * t + 15, 0 * t])])
    mpc = safelane.Mpc(min_y_m=-1.0, max_y_m=1.0)  # kept in its lane: it cannot get beside the car
    forecast = safelane.load_predictor("cv").predict(scene, np.arange(mpc.horizon_steps + 1) * mpc.step_s)
    free = mpc.solve(STATE_AT_SPEED, start="cold")
    r = mpc.solve(STATE_AT_SPEED, obstacles=forecast, start="cold")
    assert r["obstacles_in_nlp"] == 1 and free["obstacles_in_nlp"] == 0
    assert r["first_input"][1] < -3.0 < free["first_input"][1]
    assert r["states"][-1, 3] < 17.0  # near the leader's speed at the end
    assert np.all(r["states"][:, 0] < forecast[0, :, 0] - 4.5)  # never reaches the car's centre minus a length


def test_settings_and_bad_input():
    mpc = safelane.Mpc(config={"mpc": {"horizon_steps": 20}})
    assert mpc.horizon_steps == 20
    assert mpc.solve(STATE_AT_SPEED, start="cold")["states"].shape == (21, 6)
    with pytest.raises(safelane.InputError, match="mpc.horizon_steps"):
        safelane.Mpc(config={"mpc": {"horizon_steps": 0}})
    with pytest.raises(safelane.InvalidParameter) as e:
        mpc.solve([0.0, 0.0, 25.0])
    assert e.value.field == "state"
    with pytest.raises(ValueError, match=r"obstacles: needs an array of shape \(vehicles, times, 4 or 5\) = \(1, 21, 4 or 5\).*got shape \(1, 3, 4\)"):
        mpc.solve(STATE_AT_SPEED, obstacles=np.zeros((1, 3, 4)))
    del e, mpc  # the traceback in e holds this frame, and so the MPC and its Ipopt lock
