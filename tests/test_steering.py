"""
The steering experiment (paper V-B, Fig. 2) on the default scenario, in one process.

The in-process run equals the three-process DDS run to the last bit
(``test_ros_system.py``), so its behaviour is the main job's. The slow test at the end runs
the main job itself and reads what it wrote. The steering scenario ends heading the way it
started, so a second, shorter one checks that a heading the leader sets is kept.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys

from biped_bringup.in_process import walk_scenario
from biped_bringup.scenario import load_scenario, scenario_from_dict
from biped_controller.gait_file import load_gait
from biped_description.clearance import clearance
from biped_description.kinematics import theta, theta_rate
from biped_description.params import load_params
from biped_description.resources import share_path
from biped_gait.closed_loop import walk
from biped_gait.gaits import gait_path, NOMINAL
from mcap_ros2.reader import read_ros2_messages
import numpy as np
import pytest


@pytest.fixture(scope="module")
def scenario():
    return load_scenario()


@pytest.fixture(scope="module")
def run(biped, scenario):
    return walk_scenario(scenario, biped)


@pytest.fixture(scope="module")
def unforced(biped):
    return walk(biped, load_gait(gait_path(NOMINAL)), 12)


def _in(series, t0, t1):
    return (series["t"] >= t0) & (series["t"] < t1)


def _leader_heading_rate(leader, t):
    heading = np.unwrap([leader.trajectory(x).heading for x in t])
    return np.gradient(heading, t)


def _reduced(record):
    """Return the pre-impact state without the yaw q1 (the map is yaw-equivariant)."""
    return np.r_[record.q_minus[1:], record.dq_minus]


def test_the_biped_walks_the_whole_scenario_clear_of_the_obstacles(run, scenario):
    result, _ = run
    assert result.failure is None
    assert result.final.t >= scenario.duration - 1e-6
    assert len(result.steps) >= 40
    base = result.series["base_position"]
    assert clearance(base[:, :2], scenario.obstacles).min() >= load_params().body_radius
    # The passage is narrow: the base comes within half a metre of both obstacles.
    for obstacle in scenario.obstacles:
        assert clearance(base[:, :2], [obstacle]).min() < 0.5


def test_the_force_rises_along_x_while_the_leader_speeds_up_and_along_y_as_it_turns_left(
        run):
    result, leader = run
    series, force = result.series, result.series["force"]
    before = _in(series, 1.0, 3.0)
    assert np.abs(force[before, :2].mean(axis=0)).max() < 0.1
    # The profile speeds up from 3 s to 6 s; the path is still straight until about 4 s.
    assert force[_in(series, 5.5, 6.5), 0].mean() > force[before, 0].mean() + 0.5
    turning_left = _leader_heading_rate(leader, series["t"]) > 0.02
    assert turning_left.sum() > 3000
    assert force[turning_left, 1].mean() > force[before, 1].mean() + 0.5


def test_the_biped_speed_per_step_converges_to_the_leaders(run):
    result, leader = run
    steps = result.steps

    def leader_speed(step):
        a = leader.intended(step.start, None).position
        b = leader.intended(step.start + step.duration, None).position
        return np.linalg.norm((b - a)[:2]) / step.duration

    last = steps[-5:]
    biped = np.mean([s.speed for s in last])
    assert biped == pytest.approx(np.mean([leader_speed(s) for s in last]), rel=0.05)
    # ... and on the fast stretch (0.65 m/s from 6 s to 13 s), once it has caught up.
    fast = [s for s in steps if 10.0 <= s.start <= 12.5]
    assert np.mean([s.speed for s in fast]) == pytest.approx(
        np.mean([leader_speed(s) for s in fast]), rel=0.05)
    assert max(s.speed for s in steps) > 1.1 * steps[0].speed


def test_theta_keeps_its_range_while_its_rate_changes(run):
    result, _ = run
    series, steps = result.series, result.steps
    first = [int(np.searchsorted(series["t"], s.start)) for s in steps]
    # theta at the impact itself: the first tick comes up to one control period later.
    theta_plus = [theta(series["q"][i]) - theta_rate(series["dq"][i]) * (series["t"][i] - s.start)
                  for i, s in zip(first, steps)]
    theta_minus = [theta(s.q_minus) for s in steps]
    assert np.ptp(theta_plus) < 1e-4 and np.ptp(theta_minus) < 1e-4
    # The impact pose is the constraints' too: each footprint lands at the same place in the
    # frame of the stance foot's heading, whatever the turn.
    along_heading = [(b.foot - a.foot)[:2] @ (np.cos(b.heading), np.sin(b.heading))
                     for a, b in zip(steps, steps[1:])]
    assert np.ptp(along_heading) < 1e-4
    rates = [(a - b) / s.duration for a, b, s in zip(theta_plus, theta_minus, steps)]
    assert max(rates) > 1.1 * min(rates)


def test_after_the_passage_the_biped_settles_near_the_unforced_cycle_and_keeps_its_heading(
        run, unforced):
    result, leader = run
    steps = result.steps
    cycle = {s.stance: _reduced(s) for s in unforced.steps[-2:]}
    distance = np.array([np.linalg.norm(_reduced(s) - cycle[s.stance]) for s in steps])
    assert distance[-1] < 0.15 * distance.max()
    # Converged: the last same-stance steps repeat, unlike those in the turn.
    change = np.array([np.linalg.norm(_reduced(steps[k]) - _reduced(steps[k - 2]))
                       for k in range(2, len(steps))])
    assert change[-4:].max() < 0.01 < 0.1 < change.max()
    # The leader ends heading along +x again; the force is small and the biped keeps that
    # heading (averaged over a stride: q1 swings with each step).
    series = result.series
    settled = _in(series, steps[-10].start, series["t"][-1] + 1.0)
    assert np.abs(series["force"][settled, :2].mean(axis=0)).max() < 0.1
    leader_heading = leader.trajectory(series["t"][-1]).heading
    assert abs(leader_heading) < 0.01
    stride_heading = np.array([(a.heading + b.heading) / 2
                               for a, b in zip(steps[-10::2], steps[-9::2])])
    assert np.abs(stride_heading - leader_heading).max() < 0.02
    assert np.ptp(stride_heading) < 0.01


def test_the_heading_the_leader_sets_is_kept_once_the_force_is_near_zero(biped):
    """
    Paper IV-B: a force can turn the biped, and none is needed to keep the new heading.

    The leader turns left by 0.3 rad and walks on at the gait's speed.
    """
    scenario = scenario_from_dict({
        "scenario": "turn_and_hold", "gait": "nominal", "duration": 20.0,
        "control_rate": 1000.0,
        "leader": {"stiffness": 10.0, "damping": 2.0, "speed": [[0.0, 0.577]],
                   "path": {"waypoints": [[0.31, -0.05], [2.5, -0.05], [4.5, 0.35],
                                          [6.5, 0.95], [30.0, 8.25]]}}})
    result, leader = walk_scenario(scenario, biped)
    assert result.failure is None
    series, steps = result.series, result.steps
    heading = leader.trajectory(series["t"][-1]).heading
    assert heading == pytest.approx(0.30, abs=0.01)
    settled = _in(series, series["t"][-1] - 5.0, series["t"][-1] + 1.0)
    assert np.abs(series["force"][settled, :2].mean(axis=0)).max() < 0.1
    stride_heading = np.array([(a.heading + b.heading) / 2
                               for a, b in zip(steps[-12::2], steps[-11::2])])
    assert np.abs(stride_heading - heading).max() < 0.02
    assert np.ptp(stride_heading) < 0.01


def test_a_sharp_turn_exceeds_the_stance_ankle_roll_actuator(biped):
    scenario = load_scenario(share_path("biped_bringup", "config/scenarios/sharp_turn.yaml"))
    result, _ = walk_scenario(scenario, biped, record=False)
    assert result.failure is not None
    assert result.failure.reason.value == "torque_limit"
    assert "ankle_roll" in result.failure.message
    assert 4.0 < result.failure.time < 7.0


@pytest.mark.slow
def test_the_main_job_writes_its_recording_summary_and_figures(tmp_path, run):
    """``biped run`` with no argument: the default scenario over DDS, as the README says."""
    env = {**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    completed = subprocess.run([sys.executable, "-m", "biped_bringup.cli", "run"], env=env,
                               cwd=tmp_path, capture_output=True, text=True, timeout=1800)
    assert completed.returncode == 0, completed.stderr[-3000:]
    out = (tmp_path / "runs" / "latest").resolve()
    assert "steps =" in completed.stderr and "m/s" in completed.stderr   # progress
    summary = json.loads((out / "summary.json").read_text())
    result, _ = run
    assert summary["completed"] and summary["steps"] == len(result.steps)
    assert summary["min_obstacle_clearance"] >= summary["body_radius"] == 0.2
    assert summary["final_speed"] == pytest.approx(result.steps[-1].speed, rel=1e-3)
    assert summary["tracking_error"]["max"] < 0.5
    for name in ("workspace", "force", "speed", "theta", "heading"):
        assert (out / f"{name}.png").stat().st_size > 10_000
    # An independent reader: the recorded hip path is the in-process one.
    hips = np.array([(m.ros_msg.pose.pose.position.x, m.ros_msg.pose.pose.position.y)
                     for m in read_ros2_messages(str(next((out / "run").glob("*.mcap"))),
                                                 topics=["/odom"])])
    assert np.abs(hips - result.series["base_position"][:len(hips), :2]).max() < 1e-9
