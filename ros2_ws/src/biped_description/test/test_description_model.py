"""
The robot model against independent computations.

Its own numpy kinematics, the URDF (a floating-base tree rooted at the pelvis) and the laws of
mechanics.
"""
from pathlib import Path

from biped_description import dynamics
from biped_description.arm import hand_in_shoulder
from biped_description.joints import (chart_inputs, joint_states, joint_torques, NJ,
                                      PHYSICAL_JOINTS)
from biped_description.kinematics import (hand_jacobian, link_poses, link_velocities, mirror,
                                          mirror_vector, relabel, swing_foot)
from biped_description.model import LINK_FRAMES, load_biped
from biped_description.params import load_params
from biped_description.sensors import quaternion, rotation
from biped_description.urdf import generate_urdf
import independent_kinematics as ik
import numpy as np
import pinocchio as pin
import pytest

PACKAGE = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def biped():
    return load_biped()


def random_states(n, seed=1):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        yield rng.uniform(-0.6, 0.6, 12), rng.uniform(-2.0, 2.0, 12)


def test_parameters_are_the_design_table():
    params = load_params()
    assert params.total_mass == pytest.approx(34.5)
    assert params.hip_width == 0.20 and params.shoulder_position == (0.10, 0.0, 0.45)
    assert params.limits.friction_coefficient == 0.6


def test_committed_urdf_is_what_the_generator_produces():
    committed = (PACKAGE / "urdf" / "biped.urdf").read_text()
    assert committed == generate_urdf(load_params()), (
        "urdf/biped.urdf is stale: run biped-urdf --out "
        "ros2_ws/src/biped_description/urdf/biped.urdf")


#: URDF joint -> the kind of joint whose range the robot file gives.
JOINT_KIND = {**{f"{side}_{kind}": kind for side in "lr"
                 for kind in ("hip_roll", "hip_pitch", "knee", "ankle_roll")},
              "shoulder_yaw": "shoulder_yaw", "shoulder_pitch": "shoulder_pitch",
              "elbow": "elbow"}


def test_urdf_limits_collisions_and_materials_are_the_robot_files():
    """Read as a viewer or ros2_control would: every joint's limits, every shape's two uses."""
    import xml.etree.ElementTree as ElementTree

    params = load_params()
    robot = ElementTree.parse(PACKAGE / "urdf" / "biped.urdf").getroot()
    colours = {m.get("name"): m.find("color").get("rgba") for m in robot.findall("material")}
    effort = {"hip_roll": params.limits.leg_torque, "hip_pitch": params.limits.leg_torque,
              "knee": params.limits.leg_torque, "ankle_roll": params.limits.foot_roll_torque,
              "shoulder_yaw": params.limits.arm_torque,
              "shoulder_pitch": params.limits.arm_torque, "elbow": params.limits.arm_torque}
    revolute = [j for j in robot.findall("joint") if j.get("type") == "revolute"]
    assert sorted(j.get("name") for j in revolute) == sorted(PHYSICAL_JOINTS)
    for joint in revolute:
        kind, limit = JOINT_KIND[joint.get("name")], joint.find("limit")
        lower, upper = params.range_of(kind)
        assert (float(limit.get("lower")), float(limit.get("upper"))) == (lower, upper)
        assert float(limit.get("effort")) == effort[kind]
        assert -3.14 < lower < upper < 3.14
    drawn = [link for link in robot.findall("link") if link.find("visual") is not None]
    assert len(drawn) == 9          # torso, 2 thighs, 2 shins, 2 feet, 2 arm links
    for link in drawn:
        visual, collision = link.find("visual"), link.find("collision")
        assert collision is not None, link.get("name")
        assert [(shape.tag, shape.attrib) for shape in collision.find("geometry")] == [
            (shape.tag, shape.attrib) for shape in visual.find("geometry")]
        assert collision.find("origin").attrib == visual.find("origin").attrib
        assert colours[visual.find("material").get("name")].count(" ") == 3


def test_mass_matrix_is_the_hessian_of_an_independent_kinetic_energy(biped):
    chart, params = biped["left"], biped.params
    data = chart.model.createData()
    for q, _ in random_states(3):
        mass = dynamics.mass_matrix(chart, data, q)
        eye = np.eye(12)
        energy = {(i, j): ik.kinetic_energy(params, q, eye[i] + eye[j])
                  for i in range(12) for j in range(i, 12)}
        # T is quadratic in dq, so polarization gives its Hessian exactly: with
        # E_ab = T(e_a + e_b), D_aa = E_aa / 2 and D_ab = E_ab - (E_aa + E_bb) / 4.
        hessian = np.empty((12, 12))
        for i in range(12):
            for j in range(12):
                a, b = min(i, j), max(i, j)
                hessian[i, j] = (energy[a, a] / 2 if a == b else
                                 energy[a, b] - energy[a, a] / 4 - energy[b, b] / 4)
        np.testing.assert_allclose(mass, hessian, rtol=0, atol=1e-8)
        assert np.all(np.linalg.eigvalsh(mass) > 0)


def test_gravity_is_the_gradient_of_an_independent_potential(biped):
    chart, params = biped["left"], biped.params
    data = chart.model.createData()
    h = 1e-3
    for q, _ in random_states(3, seed=2):
        gradient = np.array([
            (-ik.potential_energy(params, q + 2 * h * e)
             + 8 * ik.potential_energy(params, q + h * e)
             - 8 * ik.potential_energy(params, q - h * e)
             + ik.potential_energy(params, q - 2 * h * e))
            / (12 * h) for e in np.eye(12)])
        np.testing.assert_allclose(dynamics.gravity_vector(chart, data, q), gradient, atol=1e-8)
        assert dynamics.potential_energy(chart, data, q) == pytest.approx(
            ik.potential_energy(params, q), abs=1e-10)


def test_coriolis_matrix_makes_mass_matrix_rate_minus_twice_it_skew(biped):
    chart = biped["left"]
    data = chart.model.createData()
    h = 1e-6
    for q, dq in random_states(2, seed=3):
        d_rate = (dynamics.mass_matrix(chart, data, q + h * dq)
                  - dynamics.mass_matrix(chart, data, q - h * dq)) / (2 * h)
        coriolis = dynamics.coriolis_matrix(chart, data, q, dq)
        skew = d_rate - 2 * coriolis
        np.testing.assert_allclose(skew, -skew.T, atol=1e-6)
        np.testing.assert_allclose(coriolis @ dq + dynamics.gravity_vector(chart, data, q),
                                   dynamics.nonlinear_effects(chart, data, q, dq), atol=1e-10)


def test_hand_and_swing_foot_match_independent_kinematics(biped):
    chart, params = biped["left"], biped.params
    data = chart.model.createData()
    for q, _ in random_states(3, seed=4):
        _, points = ik.bodies(params, q)
        hand, _ = hand_jacobian(chart, data, q)
        foot, _ = swing_foot(chart, data, q, np.zeros(12))
        np.testing.assert_allclose(hand, points["hand"], atol=1e-12)
        np.testing.assert_allclose(foot, points["r_sole"], atol=1e-12)


def test_hand_jacobian_gives_the_virtual_work_of_a_hand_force(biped):
    chart = biped["left"]
    data = chart.model.createData()
    force = np.array([12.0, -7.0, 3.0])
    for q, dq in random_states(3, seed=5):
        p0, jac = hand_jacobian(chart, data, q)
        for h in (1e-4, 1e-5):
            p1, _ = hand_jacobian(chart, data, q + h * dq)
            work = force @ (p1 - p0)
            # F . dp_E = (J_E^T F) . dq to first order; the remainder is O(h^2).
            assert work == pytest.approx((jac.T @ force) @ (h * dq), abs=50 * h * h)


def urdf_state(urdf_model, chart, data, q, dq):
    """Return the URDF (floating-base) model's configuration and velocity for a chart state."""
    poses = link_poses(chart, data, q, np.zeros(3))
    twists = link_velocities(chart, data, q, dq)
    base = poses["base_link"]
    positions, velocities = joint_states(chart, data, q, dq)
    q_urdf = np.zeros(urdf_model.nq)
    v_urdf = np.zeros(urdf_model.nv)
    q_urdf[:7] = pin.SE3ToXYZQUAT(base)
    v_urdf[:3] = base.rotation.T @ twists["base_link"].linear   # free flyer: body frame
    v_urdf[3:6] = base.rotation.T @ twists["base_link"].angular
    for name, position, velocity in zip(PHYSICAL_JOINTS, positions, velocities):
        joint = urdf_model.joints[urdf_model.getJointId(name)]
        q_urdf[joint.idx_q] = position
        v_urdf[joint.idx_v] = velocity
    return q_urdf, v_urdf, poses


@pytest.mark.parametrize("side", ["left", "right"])
def test_urdf_model_agrees_with_the_chart(biped, side):
    """Same link poses, kinetic and potential energy from the pelvis-rooted URDF tree."""
    urdf_model = pin.buildModelFromUrdf(str(PACKAGE / "urdf" / "biped.urdf"),
                                        pin.JointModelFreeFlyer())
    urdf_model.gravity = pin.Motion(np.array([0, 0, -biped.params.gravity, 0, 0, 0]))
    urdf_data = urdf_model.createData()
    chart = biped[side]
    data = chart.model.createData()
    for q, dq in random_states(4, seed=6):
        q_urdf, v_urdf, poses = urdf_state(urdf_model, chart, data, q, dq)
        pin.framesForwardKinematics(urdf_model, urdf_data, q_urdf)
        for name in LINK_FRAMES:
            pose = urdf_data.oMf[urdf_model.getFrameId(name)]
            np.testing.assert_allclose(pose.translation, poses[name].translation, atol=1e-12)
            np.testing.assert_allclose(pose.rotation, poses[name].rotation, atol=1e-12)
        assert pin.computeKineticEnergy(urdf_model, urdf_data, q_urdf, v_urdf) == pytest.approx(
            dynamics.kinetic_energy(chart, data, q, dq), rel=1e-12)
        assert pin.computePotentialEnergy(urdf_model, urdf_data, q_urdf) == pytest.approx(
            dynamics.potential_energy(chart, data, q), rel=1e-12)


def zero_swing_foot_velocity(chart, data, q, dq):
    """Linear velocity of the stance pivot that brings the swing foot to rest."""
    _, velocity = swing_foot(chart, data, q, dq)
    return -velocity


@pytest.mark.parametrize("side", ["left", "right"])
def test_relabelling_moves_no_link(biped, side):
    chart, other = biped[side], biped["right" if side == "left" else "left"]
    data, data_other = chart.model.createData(), other.model.createData()
    p_stance = np.array([1.3, -0.4, 0.0])
    for q, dq in random_states(5, seed=7):
        pivot_velocity = zero_swing_foot_velocity(chart, data, q, dq)
        before = link_poses(chart, data, q, p_stance)
        twists_before = link_velocities(chart, data, q, dq)
        q_new, dq_new, p_new = relabel(chart, other, data, q, dq, p_stance)
        after = link_poses(other, data_other, q_new, p_new)
        twists_after = link_velocities(other, data_other, q_new, dq_new)
        for name in LINK_FRAMES:
            np.testing.assert_allclose(after[name].translation, before[name].translation,
                                       atol=1e-10)
            np.testing.assert_allclose(after[name].rotation, before[name].rotation, atol=1e-10)
            np.testing.assert_allclose(twists_after[name].linear,
                                       twists_before[name].linear + pivot_velocity, atol=1e-10)
            np.testing.assert_allclose(twists_after[name].angular,
                                       twists_before[name].angular, atol=1e-10)


def test_relabelling_keeps_heading_continuous(biped):
    chart, other = biped["left"], biped["right"]
    data = chart.model.createData()
    q = np.zeros(12)
    q[0] = 3.1  # near pi: the new chart's yaw must not jump by 2 pi
    q_new, _, _ = relabel(chart, other, data, q, np.zeros(12), np.zeros(3))
    assert abs(q_new[0] - q[0]) < 0.5


def test_charts_are_mirror_images(biped):
    left, right = biped["left"], biped["right"]
    data_l, data_r = left.model.createData(), right.model.createData()
    rng = np.random.default_rng(8)
    for q, dq in random_states(4, seed=9):
        u = rng.uniform(-20, 20, 10)
        force = rng.uniform(-10, 10, 3)
        poses_l = link_poses(left, data_l, q, np.zeros(3))
        poses_r = link_poses(right, data_r, mirror(q), np.zeros(3))
        for name in LINK_FRAMES:
            swapped = {"l": "r", "r": "l"}.get(name[0], name[0]) + name[1:] if name[1] == "_" \
                else name
            np.testing.assert_allclose(poses_r[swapped].translation,
                                       mirror_vector(poses_l[name].translation), atol=1e-12)
        from biped_sim.core.flow import acceleration  # the flow is tested in biped_sim
        acc_l = acceleration(left, data_l, q, dq, u, force)
        acc_r = acceleration(right, data_r, mirror(q), mirror(dq), mirror(np.r_[0, 0, u])[2:],
                             mirror_vector(force))
        np.testing.assert_allclose(acc_r, mirror(acc_l), atol=1e-9)


def test_physical_torques_map_to_chart_inputs_and_back():
    rng = np.random.default_rng(10)
    for side in ("left", "right"):
        u = rng.uniform(-50, 50, 10)
        np.testing.assert_array_equal(chart_inputs(side, joint_torques(side, u)), u)
    tau = np.zeros(NJ)
    tau[PHYSICAL_JOINTS.index("r_ankle_roll")] = 5.0  # the swing foot's roll motor, left stance
    assert not np.any(chart_inputs("left", tau))
    assert chart_inputs("right", tau)[0] == -5.0


def test_hand_in_shoulder_matches_the_model(biped):
    chart = biped["right"]
    data = chart.model.createData()

    def relative(q):
        poses = link_poses(chart, data, q, np.zeros(3))
        return poses["base_link"].rotation.T @ (poses["hand"].translation
                                                - poses["shoulder"].translation)
    for q, dq in random_states(3, seed=11):
        p, jac, drift = hand_in_shoulder(biped.params, q[9:], dq[9:])
        np.testing.assert_allclose(p, relative(q), atol=1e-14)
        h = 1e-6
        for i in range(3):
            e = np.zeros(12)
            e[9 + i] = h
            np.testing.assert_allclose(jac[:, i], (relative(q + e) - relative(q - e)) / (2 * h),
                                       atol=1e-9)
        arm_rate = np.r_[np.zeros(9), dq[9:]]
        h = 1e-4
        second = (relative(q + h * arm_rate) - 2 * relative(q) + relative(q - h * arm_rate)) / h**2
        np.testing.assert_allclose(drift, second, atol=1e-6)


def test_a_quaternions_rotation_is_eigens_and_orthonormal():
    rng = np.random.default_rng(7)
    for xyzw in rng.normal(size=(500, 4)) * rng.uniform(0.1, 3.0, size=(500, 1)):
        matrix = rotation(xyzw)
        x, y, z, w = xyzw
        eigen = pin.Quaternion(w, x, y, z).normalized().toRotationMatrix()
        np.testing.assert_allclose(matrix, eigen, rtol=0, atol=1e-14)
        np.testing.assert_allclose(matrix @ matrix.T, np.eye(3), atol=1e-14)
        assert np.linalg.det(matrix) == pytest.approx(1.0, abs=1e-14)
        np.testing.assert_allclose(quaternion(matrix), np.sign(w) * xyzw / np.linalg.norm(xyzw),
                                   atol=1e-14)
