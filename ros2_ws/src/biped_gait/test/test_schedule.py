"""
The gait library and the law that moves between its gaits at impacts.

The scheduler reads only the robot's own post-impact state: a leader who pulls harder makes
the hip faster, and the law moves up the library; the correction term starts each switched
step on the new gait's constraints, so the outputs start at zero there as after any impact.
"""
from dataclasses import replace
import shutil

from biped_controller.core import schedule
from biped_controller.core.gait import between
from biped_controller.core.law import HZDController
from biped_controller.core.schedule import controller_for, GaitLibrary, hip_motion, \
    hip_speed, ScheduledController
from biped_controller.gait_file import GaitError, load_gait, load_library
from biped_gait import closed_loop
from biped_gait.closed_loop import walk
from biped_gait.gaits import FIRST_WALK, gait_path, NOMINAL
import numpy as np
import pinocchio as pin
import pytest
import yaml


@pytest.fixture(scope="module")
def two_gaits():
    """first_walk and nominal: their cycles' post-impact hip speeds differ by 0.05 m/s."""
    return GaitLibrary("pair", (load_gait(gait_path(FIRST_WALK)), load_gait(gait_path(NOMINAL))),
                       start=0)


def test_the_cue_is_the_hips_horizontal_speed_from_the_stance_foot(biped, gait):
    q, dq = gait.start["q"], gait.start["dq"]
    chart = biped["left"]
    data = chart.model.createData()
    # A finite difference of the hip's position along the state's own velocity.
    h = 1e-7
    pin.framesForwardKinematics(chart.model, data, q)
    before = data.oMf[chart.frame["base_link"]].translation.copy()
    pin.framesForwardKinematics(chart.model, data, q + h * dq)
    after = data.oMf[chart.frame["base_link"]].translation.copy()
    assert hip_speed(biped, "left", q, dq) == pytest.approx(
        np.hypot(*((after - before)[:2] / h)), rel=1e-6)
    # Moving backward, the same speed reads negative: not as walking forward.
    assert hip_speed(biped, "left", q, -dq) == pytest.approx(-hip_speed(biped, "left", q, dq))


def test_a_library_of_one_gait_is_the_plain_law(biped, gait):
    assert isinstance(controller_for(biped, GaitLibrary.of(gait)), HZDController)


def pull(_t, _state):
    return np.array([3.0, 0.0, 0.0])       # N, forward: the hip speeds up


def test_a_forward_pull_moves_the_law_up_the_library_and_none_keeps_it(biped, two_gaits):
    controller = ScheduledController(biped, two_gaits)
    assert controller.cues[1] > controller.cues[0]
    pulled = walk(biped, two_gaits, 10, force=pull)
    alone = walk(biped, two_gaits, 10)
    assert pulled.failure is None and alone.failure is None
    assert {r.gait for r in alone.steps} == {FIRST_WALK}
    ran = [r.gait for r in pulled.steps]
    assert ran[0] == FIRST_WALK and NOMINAL in ran, ran
    # Once up, it stays up while the pull lasts: the hysteresis holds it.
    assert ran[ran.index(NOMINAL):] == [NOMINAL] * (len(ran) - ran.index(NOMINAL)), ran


def test_the_force_cue_adds_the_hand_force_along_the_hips_motion_before_the_impact(
        biped, two_gaits):
    gait = two_gaits.gaits[1]
    q, dq = gait.start["q"], gait.start["dq"]
    plain = ScheduledController(biped, two_gaits)
    cued = ScheduledController(biped, GaitLibrary("pair", two_gaits.gaits, 0, force_cue=0.1))
    velocity, _ = hip_motion(biped, "left", q, dq)
    back = np.r_[-0.25 * velocity / np.linalg.norm(velocity), 0.0]      # N
    across = np.r_[np.array([-velocity[1], velocity[0]]) / np.linalg.norm(velocity), 0.0]
    for controller in (plain, cued):
        assert controller.target("left", q, dq) == pytest.approx(1.0)   # no tick yet
        controller("left", q, dq, back)
    # 0.1 m/s per N times 0.25 N back: the cue of a hip 0.025 m/s slower.
    gap = cued.cues[1] - cued.cues[0]
    assert cued.target("left", q, dq) == pytest.approx(1.0 - 0.025 / gap, rel=1e-9)
    assert plain.target("left", q, dq) == pytest.approx(1.0)
    cued("left", q, dq, 3.0 * across)                 # a force across the motion: no cue
    assert cued.target("left", q, dq) == pytest.approx(1.0)


def test_the_force_change_cue_adds_how_much_the_pull_grew_since_the_last_impact(
        biped, two_gaits):
    gait = two_gaits.gaits[1]
    q, dq = gait.start["q"], gait.start["dq"]
    cued = ScheduledController(biped, replace(two_gaits, force_change_cue=0.2))
    velocity, _ = hip_motion(biped, "left", q, dq)
    back = np.r_[-velocity / np.linalg.norm(velocity), 0.0]             # 1 N, unit
    gap = cued.cues[1] - cued.cues[0]
    cued("left", q, dq, 0.5 * back)
    assert cued.target("left", q, dq) == pytest.approx(1.0)   # a first pull: no change yet
    cued("left", q, dq, 0.6 * back)
    # 0.2 m/s per N times 0.1 N more pull: the cue of a hip 0.02 m/s slower.
    assert cued.target("left", q, dq) == pytest.approx(1.0 - 0.02 / gap, rel=1e-9)
    cued("left", q, dq, 0.6 * back)                   # a pull that holds: no change
    assert cued.target("left", q, dq) == pytest.approx(1.0)
    # Easing by 0.1 N, read at the slower gait's own state: the cue of a hip 0.02 m/s faster.
    slow = two_gaits.gaits[0]
    q, dq = slow.start["q"], slow.start["dq"]
    velocity, _ = hip_motion(biped, "left", q, dq)
    cued("left", q, dq, np.r_[-0.5 * velocity / np.linalg.norm(velocity), 0.0])
    assert cued.target("left", q, dq) == pytest.approx(0.02 / gap, rel=1e-9)


def test_a_switched_step_starts_on_the_new_gaits_constraints(biped, two_gaits):
    result = walk(biped, two_gaits, 10, force=pull, record=True)
    assert result.failure is None
    series = result.series
    firsts = np.flatnonzero(np.diff(series["stance"]) != 0) + 1
    switched = [k for k, r in zip(firsts, result.steps[1:])
                if r.gait != result.steps[0].gait][:1]
    assert switched, [r.gait for r in result.steps]
    # At the first tick of every step, switched or not, the leg outputs and their rates are
    # zero: the correction term cancels the difference to the step's gait.
    assert np.abs(series["y"][firsts][:, :7]).max() < 1e-9
    assert np.abs(series["dy"][firsts][:, :7]).max() < 1e-6


def test_the_law_moves_at_most_a_quarter_gait_a_step_and_not_where_the_ankle_would_spike(
        biped, two_gaits, monkeypatch):
    controller = ScheduledController(biped, two_gaits)
    pulled = _walk_with(biped, controller, two_gaits, 10, pull)
    assert pulled.failure is None
    moves = np.diff(controller.positions)
    assert moves.max() > 0.0 and np.all(np.abs(moves) <= schedule.MAX_MOVE + 1e-12)
    assert controller.positions[-1] == pytest.approx(1.0)
    # A library's own max_move bounds its moves instead.
    wide = ScheduledController(biped, replace(two_gaits, max_move=0.5))
    _walk_with(biped, wide, two_gaits, 10, pull)
    wide_moves = np.diff(wide.positions)
    assert wide_moves.max() > schedule.MAX_MOVE and np.all(np.abs(wide_moves) <= 0.5 + 1e-12)
    # Only the latest positions are kept, so that hours of walking do not grow the law.
    monkeypatch.setattr(schedule, "HISTORY", 4)
    recent = ScheduledController(biped, two_gaits)
    _walk_with(biped, recent, two_gaits, 10, pull)
    assert len(controller.positions) > 4 and list(recent.positions) == list(
        controller.positions)[-4:]
    # With no room for any spike, and staying taken to ask nothing, every move is refused
    # and the walk stays on its gait.
    monkeypatch.setattr(schedule, "SAFE_ANKLE_ROLL", 1e-6)
    demand = ScheduledController._ankle_demand
    monkeypatch.setattr(ScheduledController, "_ankle_demand", lambda self, gait, *state: (
        0.0 if gait is self.law.gait else demand(self, gait, *state)))
    held = ScheduledController(biped, two_gaits)
    walked = _walk_with(biped, held, two_gaits, 6, pull)
    assert walked.failure is None and set(held.positions) == {0.0} and held.refused
    assert {r.gait for r in walked.steps} == {FIRST_WALK}


def test_the_gait_between_two_mixes_their_numbers_linearly(two_gaits):
    first, second = two_gaits.gaits
    middle = between(first, second, 0.25)
    np.testing.assert_allclose(middle.leg, 0.75 * first.leg + 0.25 * second.leg)
    assert middle.theta_minus == pytest.approx(0.75 * first.theta_minus
                                               + 0.25 * second.theta_minus)
    assert between(first, second, 0.0) is first and between(first, second, 1.0) is second
    with pytest.raises(ValueError, match="weight"):
        between(first, second, 1.5)


def _walk_with(biped, controller, library, steps, force):
    """Walk with this controller (to read its positions after)."""
    made = closed_loop.controller_for
    closed_loop.controller_for = lambda *args, **kwargs: controller
    try:
        return walk(biped, library, steps, force=force)
    finally:
        closed_loop.controller_for = made


def test_a_library_file_names_gait_files_beside_it_and_is_checked(tmp_path):
    for name in (FIRST_WALK, NOMINAL):
        shutil.copy(gait_path(name), tmp_path / f"{name}.yaml")
    path = tmp_path / "pair.yaml"
    path.write_text(yaml.safe_dump({"format": "biped-gait-library/1", "name": "pair",
                                    "gaits": [FIRST_WALK, NOMINAL], "start": NOMINAL}))
    library = load_library(path)
    assert [g.name for g in library.gaits] == [FIRST_WALK, NOMINAL] and library.start == 1
    assert load_gait(path).name == NOMINAL          # what a walk starts with
    for bad, field in (({"start": "other"}, "start"), ({"gaits": []}, "gaits"),
                       ({"gaits": ["../x"]}, "gaits"), ({"hysteresis": 0.7}, "hysteresis"),
                       ({"force_cue": 2.0}, "force_cue"), ({"force_cue": "x"}, "force_cue"),
                       ({"max_move": 0.0}, "max_move"), ({"max_move": "x"}, "max_move"),
                       ({"force_change_cue": -0.1}, "force_change_cue"),
                       ({"force_change_cue": "x"}, "force_change_cue"), ({"extra": 1}, "extra")):
        path.write_text(yaml.safe_dump({"format": "biped-gait-library/1", "name": "pair",
                                        "gaits": [FIRST_WALK, NOMINAL], "start": NOMINAL,
                                        **bad}))
        with pytest.raises(GaitError, match=field):
            load_library(path)


def test_a_library_out_of_speed_order_is_refused(biped, two_gaits):
    reversed_library = GaitLibrary("reversed", two_gaits.gaits[::-1])
    with pytest.raises(ValueError, match="must increase"):
        ScheduledController(biped, reversed_library)


def test_the_shipped_library_holds_stable_cycles_ordered_by_speed_from_the_default(biped):
    from biped_controller.gait_file import default_gait_file
    from biped_gait.gaits import FOLLOW, FOLLOW_LIBRARY

    library = load_library(gait_path(FOLLOW_LIBRARY))
    assert default_gait_file() == gait_path(FOLLOW_LIBRARY)
    assert library.start_gait.name == FOLLOW
    speeds = [g.measured["speed"] for g in library.gaits]
    # From 0.2 m/s up to the default, which follows faster leaders itself.
    assert speeds == sorted(speeds) and speeds[0] <= 0.2 + 1e-6
    assert library.gaits[-1] is library.start_gait
    for gait in library.gaits:       # each as verified, fingerprint checked on loading
        assert gait.measured["residual"] < 1e-8, gait.name
        assert gait.measured["largest_multiplier"] < 1.0, gait.name
        assert min(gait.measured["margins"].values()) > 0.0, gait.name
        assert gait.measured["optimization"]["converged"], gait.name
        assert gait.pull_lean == library.start_gait.pull_lean, gait.name
    controller = ScheduledController(biped, library)
    assert np.all(np.diff(controller.cues) > 0.0)
