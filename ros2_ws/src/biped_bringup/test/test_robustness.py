"""
Sensor noise and model error in the closed loop and the sweep.

Zero noise is the noiseless walk to the bit; noise is reproduced by its seed; the noise at
impact reaches only the correction term; a mass error changes the plant's robot and not
the controller's model.
"""
from biped_bringup.in_process import walk_scenario
from biped_bringup.scenario import scenario_from_dict
from biped_bringup.sweep import case as sweep_case
from biped_bringup.sweep import spec as sweep_spec
from biped_description.resources import share_path
from biped_gait import closed_loop
from biped_gait.closed_loop import walk
from biped_gait.robustness import (link_mass_factors, LINKS, mass_error_biped, VelocityNoise,
                                   with_link_masses)
import numpy as np
import pytest

#: A leader at the gait's speed along +x, for 1.5 s (about three steps).
SCENARIO = {"gait": "nominal", "duration": 1.5, "control_rate": 1000.0,
            "leader": {"stiffness": 10.0, "damping": 2.0,
                       "path": {"waypoints": [[0.0, 0.0], [5.0, 0.0]]},
                       "speed": [[0.0, 0.577]]}}
SERIES = ("t", "q", "dq", "y", "dy", "joint_torques", "force")


@pytest.fixture(scope="module")
def scenario():
    return scenario_from_dict(SCENARIO)


@pytest.fixture(scope="module")
def noiseless(scenario, biped):
    result, _ = walk_scenario(scenario, biped)
    return result


def first_ticks(result):
    """Return the index of each step's first tick (the walk's first included)."""
    return np.r_[0, np.flatnonzero(np.diff(result.series["stance"]) != 0) + 1]


def assert_same_walk(a, b):
    for key in SERIES:
        np.testing.assert_array_equal(a.series[key], b.series[key], err_msg=key)
    assert [s.foot.tolist() for s in a.steps] == [s.foot.tolist() for s in b.steps]


def test_zero_noise_and_no_mass_error_walk_the_noiseless_walk_to_the_bit(scenario, biped,
                                                                         noiseless):
    result, _ = walk_scenario(scenario, biped, noise=VelocityNoise(0.0, 0.0, seed=9),
                              plant_biped=mass_error_biped(biped, 0.0, seed=9))
    assert noiseless.failure is None and len(noiseless.steps) >= 2
    assert_same_walk(result, noiseless)


def test_a_noisy_walk_is_reproduced_by_its_seed_and_changed_by_another(scenario, biped,
                                                                       noiseless):
    noise = VelocityNoise(joint=0.0005, impact=0.002, seed=3)
    first, _ = walk_scenario(scenario, biped, noise=noise)
    again, _ = walk_scenario(scenario, biped, noise=VelocityNoise(0.0005, 0.002, seed=3))
    other, _ = walk_scenario(scenario, biped, noise=VelocityNoise(0.0005, 0.002, seed=4))
    assert_same_walk(first, again)
    assert not np.array_equal(first.series["joint_torques"], other.series["joint_torques"])
    assert not np.array_equal(first.series["joint_torques"], noiseless.series["joint_torques"])


def test_noise_at_impact_reaches_the_correction_term_and_nothing_else(scenario, biped,
                                                                      noiseless):
    """
    h_c set from noisy rates leaves the leg outputs' rates off by about the noise.

    Positions are not corrupted, so the outputs themselves still start at zero; on the
    noiseless walk both start at zero (``test_closed_loop``).
    """
    deviation = 0.002
    result, _ = walk_scenario(scenario, biped, noise=VelocityNoise(impact=deviation, seed=1))
    ticks = first_ticks(result)
    y, dy = result.series["y"][ticks, :7], result.series["dy"][ticks, :7]
    assert np.abs(y).max() < 1e-9
    assert 0.2 * deviation < np.sqrt(np.mean(dy ** 2)) < 5.0 * deviation
    clean = noiseless.series["dy"][first_ticks(noiseless), :7]
    assert np.abs(clean).max() < 1e-9


def test_velocity_noise_needs_the_sensors(biped, gait):
    with pytest.raises(ValueError, match="through_sensors"):
        walk(biped, gait, 1, noise=VelocityNoise(joint=0.01))


def test_link_mass_factors_stay_within_the_error_and_come_from_the_seed():
    factors = link_mass_factors(0.1, seed=5)
    assert set(factors) == set(LINKS)
    assert all(0.9 <= f <= 1.1 for f in factors.values())
    assert len(set(factors.values())) == len(LINKS)        # each link its own
    assert link_mass_factors(0.1, seed=5) == factors
    assert link_mass_factors(0.1, seed=6) != factors
    with pytest.raises(ValueError, match="mass error"):
        link_mass_factors(1.0, seed=0)


def body_masses(chart_model):
    return {chart_model.names[j]: chart_model.inertias[j] for j in range(1, chart_model.njoints)}


def test_a_mass_error_scales_each_link_alike_in_both_charts_and_keeps_its_shape(biped):
    factors = link_mass_factors(0.1, seed=2)
    plant = with_link_masses(biped, factors)
    p = biped.params
    nominal_mass = {"torso": p.torso_mass, "upper_arm": p.upper_arm.mass,
                    "forearm": p.forearm.mass, **{f"{s}_{link}": getattr(p, link).mass
                                                  for s in "lr" for link in ("thigh", "shin")}}
    # The same physical link, stance in one chart and swing in the other.
    roles = {"left": {"q3_stance_roll": "l_shin", "q9_swing_knee": "r_shin",
                      "q4_stance_knee": "l_thigh", "q8_swing_hip_pitch": "r_thigh"},
             "right": {"q3_stance_roll": "r_shin", "q9_swing_knee": "l_shin",
                       "q4_stance_knee": "r_thigh", "q8_swing_hip_pitch": "l_thigh"}}
    for side, links in roles.items():
        for model_name in ("model", "model_ext"):
            ours = body_masses(getattr(plant[side], model_name))
            theirs = body_masses(getattr(biped[side], model_name))
            for joint, link in {**links, "q6_stance_hip_roll": "torso",
                                "q11_shoulder_pitch": "upper_arm",
                                "q12_elbow": "forearm"}.items():
                assert ours[joint].mass == pytest.approx(factors[link] * nominal_mass[link])
                np.testing.assert_allclose(ours[joint].inertia,
                                           factors[link] * theirs[joint].inertia)
                np.testing.assert_array_equal(ours[joint].lever, theirs[joint].lever)
            assert sum(b.mass for b in ours.values()) == pytest.approx(
                sum(factors[k] * m for k, m in nominal_mass.items()))
            # The controller's model is untouched.
            assert sum(b.mass for b in theirs.values()) == pytest.approx(p.total_mass)


def test_a_mass_error_changes_the_plant_and_not_the_controllers_model(
        scenario, biped, noiseless, monkeypatch):
    given = {}

    def spy(name, cls):
        def make(robot, *args, **kwargs):
            given[name] = robot
            return cls(robot, *args, **kwargs)
        monkeypatch.setattr(closed_loop, name, make)
    spy("HybridPlant", closed_loop.HybridPlant)
    spy("controller_for", closed_loop.controller_for)
    plant = mass_error_biped(biped, 0.1, seed=0)
    result, _ = walk_scenario(scenario, biped, plant_biped=plant)
    assert given["HybridPlant"] is plant and given["controller_for"] is biped
    total = sum(plant["left"].model.inertias[j].mass for j in range(1, 13))
    assert abs(total / biped.params.total_mass - 1.0) > 1e-3
    # The heavier or lighter robot walks on, at its own pace.
    assert result.failure is None
    durations = [s.duration for s in result.steps[:2]]
    assert not np.allclose(durations, [s.duration for s in noiseless.steps[:2]], atol=1e-4)


def case_row(tmp_path, base):
    spec = sweep_spec.spec_from_dict({"duration": 1.0, "base": base,
                                      "grids": [{"grid": {"speed_ratio": [1.0]}}]},
                                     str(tmp_path / "spec.yaml"), tmp_path)
    return sweep_case.run_case(sweep_case.case_payload(spec, spec.cases[0]))


def result_columns(row):
    return {k: v for k, v in row.items() if k not in sweep_spec.PARAMETERS
            and k not in ("case_id", "wall_time", "worker")}


def test_a_sweep_case_with_noise_is_reproduced_and_its_seed_matters_only_with_noise(tmp_path):
    noisy = {"velocity_noise": 0.001, "random_seed": 2}
    first, again = case_row(tmp_path, noisy), case_row(tmp_path, noisy)
    assert first["outcome"] != "crashed", first["failure_message"]
    assert first["case_id"] == again["case_id"]
    assert result_columns(first) == result_columns(again)
    other = case_row(tmp_path, {**noisy, "random_seed": 3})
    assert other["min_torque_margin"] != first["min_torque_margin"]
    # Without noise or mass error the seed changes nothing but the case's id.
    quiet = [case_row(tmp_path, {"random_seed": seed}) for seed in (0, 7)]
    assert quiet[0]["case_id"] != quiet[1]["case_id"]
    assert result_columns(quiet[0]) == result_columns(quiet[1])


def test_the_spec_takes_the_robustness_axes_with_integer_seeds(tmp_path):
    spec = sweep_spec.load_spec(share_path("biped_bringup", "config/sweeps/robustness.yaml"))
    assert {axis for grid in spec.grids for axis in grid.axes} == {
        "velocity_noise", "impact_velocity_noise", "mass_error", "random_seed"}
    with pytest.raises(sweep_spec.SweepSpecError, match="random_seed.*expected an integer"):
        sweep_spec.spec_from_dict({"duration": 1.0, "base": {"random_seed": 1.5},
                                   "grids": [{"grid": {"speed_ratio": [1.0]}}]})
    with pytest.raises(sweep_spec.SweepSpecError, match="integer parameter is not sampled"):
        sweep_spec.spec_from_dict({"duration": 1.0, "grids": [{"latin_hypercube": {
            "samples": 2, "ranges": {"random_seed": [0, 10]}}}]})
    with pytest.raises(ValueError, match="base.mass_error: 0.9 is outside"):
        sweep_spec.spec_from_dict({"duration": 1.0, "base": {"mass_error": 0.9},
                                   "grids": [{"grid": {"speed_ratio": [1.0]}}]})
