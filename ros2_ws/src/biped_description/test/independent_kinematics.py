"""
A second, Pinocchio-free kinematics of the left-stance chart.

Written from the paper's coordinate definitions with plain rotation matrices. Tests compare the
model against it.
"""
from __future__ import annotations

import numpy as np


def rot(axis: str, angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    if axis == "x":
        return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    if axis == "y":
        return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def bodies(params, q):
    """
    Return [(mass, com position, rotation, inertia)] of the bodies of the left-stance chart.

    The inertia is about the COM in the body frame; positions are relative to the stance foot.
    """
    th, sh, ua, fa = params.thigh, params.shin, params.upper_arm, params.forearm
    half = params.hip_width / 2
    out = []
    r_shin = rot("z", q[0]) @ rot("y", q[1]) @ rot("x", q[2])
    out.append((sh.mass, r_shin @ [0, 0, sh.length - sh.com_from_proximal], r_shin,
                np.diag(sh.inertia)))
    knee = r_shin @ [0, 0, sh.length]
    r_thigh = r_shin @ rot("y", q[3])
    out.append((th.mass, knee + r_thigh @ [0, 0, th.length - th.com_from_proximal], r_thigh,
                np.diag(th.inertia)))
    hip = knee + r_thigh @ [0, 0, th.length]
    r_torso = r_thigh @ rot("y", q[4]) @ rot("x", q[5])
    middle = hip + r_torso @ [0, -half, 0]
    out.append((params.torso_mass, middle + r_torso @ [0, 0, params.torso_com_height], r_torso,
                np.diag(params.torso_inertia)))
    swing_hip = middle + r_torso @ [0, -half, 0]
    r_swing_thigh = r_torso @ rot("x", q[6]) @ rot("y", q[7])
    out.append((th.mass, swing_hip + r_swing_thigh @ [0, 0, -th.com_from_proximal],
                r_swing_thigh, np.diag(th.inertia)))
    swing_knee = swing_hip + r_swing_thigh @ [0, 0, -th.length]
    r_swing_shin = r_swing_thigh @ rot("y", q[8])
    out.append((sh.mass, swing_knee + r_swing_shin @ [0, 0, -sh.com_from_proximal],
                r_swing_shin, np.diag(sh.inertia)))
    shoulder = middle + r_torso @ np.asarray(params.shoulder_position)
    r_upper = r_torso @ rot("z", q[9]) @ rot("y", q[10])
    arm_inertia = lambda link: np.diag(  # noqa: E731
        [link.inertia[2], link.inertia[1], link.inertia[0]])
    out.append((ua.mass, shoulder + r_upper @ [ua.com_from_proximal, 0, 0], r_upper,
                arm_inertia(ua)))
    elbow = shoulder + r_upper @ [ua.length, 0, 0]
    r_fore = r_upper @ rot("y", q[11])
    out.append((fa.mass, elbow + r_fore @ [fa.com_from_proximal, 0, 0], r_fore,
                arm_inertia(fa)))
    return out, {"hand": elbow + r_fore @ [fa.length, 0, 0],
                 "r_sole": swing_knee + r_swing_shin @ [0, 0, -sh.length]}


def kinetic_energy(params, q, dq, step=1e-3):
    """Kinetic energy from finite differences of the bodies' poses along dq (4th order)."""
    samples = {k: bodies(params, q + k * step * dq)[0] for k in (-2, -1, 1, 2)}
    energy = 0.0
    for i, (mass, _, rotation, inertia) in enumerate(bodies(params, q)[0]):
        def diff(select):
            return (-select(samples[2][i]) + 8 * select(samples[1][i])
                    - 8 * select(samples[-1][i]) + select(samples[-2][i])) / (12 * step)
        velocity = diff(lambda b: b[1])
        omega_hat = rotation.T @ diff(lambda b: b[2])
        omega = np.array([omega_hat[2, 1], omega_hat[0, 2], omega_hat[1, 0]])
        energy += 0.5 * mass * velocity @ velocity + 0.5 * omega @ inertia @ omega
    return energy


def potential_energy(params, q):
    return sum(mass * params.gravity * com[2] for mass, com, _, _ in bodies(params, q)[0])
