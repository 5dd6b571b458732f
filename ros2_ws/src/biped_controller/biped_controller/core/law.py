"""
The input-output linearizing law (12) with locomotion feedback (14) and arm impedance (15).

Outputs (8) and (9), stacked: ``y = (y_l, y_m)``,

    y_l = q_a - h_d(theta) - h_c(theta, beta)          q_a = (q3..q9)            [rad]
    y_m = p_E(q_m) - h_m(theta)                        hand rel. shoulder, torso [m]

Differentiating twice along (3): ``y'' = L_f^2 h + L_g L_f h u + L_ge L_f h F_e`` with
``L_g L_f h = J_h D^-1 B``. The law solves ``y'' = v`` for u, with

    v_l = -N_l/eps_l dy_l - K_l/eps_l^2 y_l
    v_m = M_m^-1 (F_t - N_m/eps_m dy_m - K_m/eps_m^2 y_m)

where ``F_t`` is the measured hand force rotated from odom into torso axes (the frame of
y_m), so the arm obeys the impedance (10) ``M_m y_m'' + N_m/eps_m y_m' + K_m/eps_m^2 y_m =
F_t``. Gains are scalars times identity.

Beyond the paper, for a gait with ``arm_torque_governor: true``, the arm's torque governor:
where v_m would ask an arm joint for more than ``ARM_TORQUE_SHARE`` of its torque limit,
v_m is changed just enough that it asks for that share (:meth:`HZDController.finish`). The
arm then yields to the hand force rather than the law ask a torque the arm does not have;
the leg outputs keep their v_l, and the legs' torques take the coupling. At the share or
below, the law is the paper's, bit for bit.

Beyond the paper, for a gait with ``pull_lean``, the torso leans into a pull: at each impact
the mean hand force of the step that ended, along the hip's forward axis, sets a lean
(``core.gait.PullLean``) that offsets the stance and swing hip pitch outputs for the whole
step (``Gait.leg_alpha``); the correction term cancels the change at the impact as it
cancels any post-impact error. With no pull past the gait's offset the law is the paper's.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

from biped_controller.core.bezier import Cubic
from biped_controller.core.correction import Correction
from biped_controller.core.gait import Gait
from biped_description.arm import hand_in_shoulder
from biped_description.joints import joint_torque_limits, joint_torques, NJ, PHYSICAL_JOINTS
from biped_description.kernels import chart_kernels, PREPARED_LAYOUT, PREPARED_SIZE
from biped_description.kinematics import (as_vector, hip_forward, LWA, solve, theta,
                                          THETA_GRADIENT, theta_rate, update_frames)
from biped_description.model import ARM, Biped, check_side, LEG_ACTUATED, NQ
import numpy as np
import pinocchio as pin

#: The share [-] of an arm joint's torque limit the arm's torque governor holds it to.
ARM_TORQUE_SHARE = 0.97
#: The physical arm joints, in the order of the chart's arm inputs u[7:10].
_ARM_JOINTS = [PHYSICAL_JOINTS.index(name)
               for name in ("shoulder_yaw", "shoulder_pitch", "elbow")]


@dataclass(frozen=True)
class Gains:
    """
    The gains of the law: eps_l, K_l, N_l of (14) and M_m, K_m, N_m, eps_m of (10).

    Units: eps_l [-], K_l [-], N_l [-]; M_m [kg], K_m [N/m], N_m [N s/m], eps_m [-]. Defaults: the
    paper's arm impedance, and locomotion gains giving a critically damped 143 rad/s output error:
    stiff enough that holding the torques over a 1 ms tick leaves the leg outputs below 1e-4 rad in
    the second half of a step (eps_l = 0.1 leaves about 3e-3 rad).
    """

    eps_l: float = 0.007
    K_l: float = 1.0
    N_l: float = 2.0
    M_m: float = 1.0
    K_m: float = 20.0
    N_m: float = 4.0
    eps_m: float = 0.5

    def __post_init__(self):
        for name, value in vars(self).items():
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"gain {name} must be positive, got {value}")


@dataclass(frozen=True)
class Command:
    """
    One evaluation of the law.

    u (10,) [N m]: chart generalized forces on q3..q12; joint_torques (11,) [N m] in
    ``PHYSICAL_JOINTS`` order; y, dy (10,): outputs [rad, m] and rates; theta [rad], s [-];
    condition: 2-norm condition number of L_g L_f h (evaluated every ``condition_every``
    calls, the latest value otherwise); saturated: physical joints whose
    torque exceeds its limit (the torques are not clipped).
    """

    u: np.ndarray
    joint_torques: np.ndarray
    y: np.ndarray
    dy: np.ndarray
    theta: float
    s: float
    condition: float
    saturated: tuple


_SCALAR_TERMS = {"theta": PREPARED_LAYOUT["theta"][0], "s": PREPARED_LAYOUT["s"][0]}
_ARRAY_TERMS = {name: (slice(start, start + int(np.prod(shape))), shape)
                for name, (start, *shape) in PREPARED_LAYOUT.items() if name not in _SCALAR_TERMS}


def _term(terms: np.ndarray, name: str) -> np.ndarray:
    """One prepared term of the flat layout, as a view of its shape."""
    where, shape = _ARRAY_TERMS[name]
    return terms[where].reshape(shape)


def _array_term(name: str) -> property:
    return property(lambda self: _term(self.terms, name), doc=f"the prepared {name} (a view)")


@dataclass(frozen=True)
class Prepared:
    """
    The force-free part of one evaluation of the law (:meth:`HZDController.prepare`).

    terms: one flat array in the chart kernel's layout (``biped_description.kernels``), with the
    outputs and rates y, dy, the drift L_f^2 h, the generalized bias C dq + G [N m], the map of
    the hand force into generalized forces, the torso's rotation in odom, J_h D^-1, and the
    force-free terms of v; each is a property viewing it. theta [rad], s [-].
    """

    side: str
    theta: float
    s: float
    condition: float
    terms: np.ndarray

    y = _array_term("y")
    dy = _array_term("dy")
    drift = _array_term("drift")
    bias = _array_term("bias")
    hand_force_map = _array_term("hand_force_map")
    torso = _array_term("torso")
    jm = _array_term("jm")
    v_legs = _array_term("v_legs")
    arm_damping = _array_term("arm_damping")
    arm_stiffness = _array_term("arm_stiffness")

    @property
    def decoupling(self) -> np.ndarray:
        """L_g L_f h = J_h D^-1 B, with B selecting q3..q12: the actuated columns of jm."""
        return self.jm[:, 2:]

    @classmethod
    def of_terms(cls, side: str, terms: np.ndarray, condition: float) -> Prepared:
        return cls(side, float(terms[_SCALAR_TERMS["theta"]]), float(terms[_SCALAR_TERMS["s"]]),
                   condition, terms)


class HZDController:
    """
    HZD on the legs and impedance on the arm, fused in one linearizing law (12).

    Call it each control tick with the stance side, the chart state and the measured hand
    force [N, odom axes]. When the stance side changes (a new step), the correction term's
    beta is reset from that state so the outputs and their rates start at zero.

    fast: evaluate it on the compiled chart kernels (``biped_description.kernels``); False runs
    the numpy reference, the same operations in Python.
    """

    def __init__(self, biped: Biped, gait: Gait, gains: Gains = Gains(),
                 condition_every: int = 10, fast: bool = True):
        self.biped, self.gait, self.gains = biped, gait, gains
        self.condition_every = condition_every
        self._calls = 0
        self._condition = np.nan
        self._data = {side: biped[side].model.createData() for side in ("left", "right")}
        self._torque_limits = joint_torque_limits(biped.params)
        self._torso_joint = {side: biped[side].model.frames[biped[side].frame["base_link"]]
                             .parentJoint for side in ("left", "right")}
        self.side = None
        self.correction = None
        self.lean, self.pull = 0.0, None
        self._pull_force, self._pull_ticks = [0.0, 0.0], 0
        self._kernel, self._kernel_correction = (chart_kernels(biped) if fast else None), {}
        self.set_gait(gait)

    def set_gait(self, gait: Gait) -> None:
        """
        Walk on ``gait`` from the next step on (``start_step`` sets its correction term).

        Cheap (no new kernels), so that a scheduler can move the gait at every impact.
        """
        self.gait = gait
        self._arm_limits = (ARM_TORQUE_SHARE * self._torque_limits[_ARM_JOINTS]
                            if gait.arm_torque_governor else None)
        self._arm_limit_list = None if self._arm_limits is None else self._arm_limits.tolist()
        self._set_law()

    def _set_law(self) -> None:
        gait = self.gait
        self._leg = {side: Cubic(gait.leg_alpha(side, self.lean)) for side in ("left", "right")}
        self._arm = {side: Cubic(gait.arm_alpha(side)) for side in ("left", "right")}
        if self._kernel is not None:
            params = self.biped.params
            for side, kernel in self._kernel.items():
                kernel.set_law(gait.leg_alpha(side, self.lean), gait.arm_alpha(side),
                               gait.theta_plus, gait.theta_minus, asdict(self.gains),
                               params.upper_arm.length, params.forearm.length,
                               self._torque_limits)

    @property
    def kernels(self) -> dict | None:
        """Return the compiled chart kernels by side, with this gait's law set (None: numpy)."""
        return self._kernel

    def start_step(self, side: str, q, dq) -> Correction:
        """
        Set beta so that the leg outputs and their rates vanish at (q, dq).

        With the gait's ``correction_form: cycle``, h_c'' at (q, dq) is the one the cycle has
        at its impact (``Gait.impact_curvature``); with its ``pull_lean``, the step's lean is
        set first, from ``pull``, the mean hand force [N] of the step before against the
        hip's forward axis (the same however often a step is started over, as a scheduler
        trying gaits does).
        """
        side = check_side(side)
        th, dth = theta(q), theta_rate(dq)
        if not abs(dth) > 0.0:
            raise ValueError("start_step: dtheta/dt is zero; theta cannot parametrize the step")
        if side != self.side:
            self.pull = self._pull(side, q) if self._pull_ticks else None
            self._pull_force, self._pull_ticks = [0.0, 0.0], 0
        rule = self.gait.pull_lean
        lean = rule.angle(self.pull) if rule is not None and self.pull is not None else 0.0
        if lean != self.lean:
            self.lean = lean
            self._set_law()
        s = self.gait.phase(th)
        ds = 1.0 / (self.gait.theta_minus - self.gait.theta_plus)
        h, h_s, _ = self._leg[side](s)
        error = q[LEG_ACTUATED] - h
        error_slope = dq[LEG_ACTUATED] / dth - h_s * ds
        # A step that starts past mid-step (a large disturbance) blends out half way to
        # its end instead, so the correction still decays in the step's direction.
        theta_mid = self.gait.theta_mid
        if th <= theta_mid:
            if th <= self.gait.theta_minus:
                raise ValueError(f"start_step: theta = {th:.4f} rad is already past "
                                 f"theta_minus = {self.gait.theta_minus:.4f} rad")
            theta_mid = th + 0.5 * (self.gait.theta_minus - th)
        self.side = side
        self.correction = Correction.cancelling(th, theta_mid, error, error_slope,
                                                self.gait.impact_curvature(side))
        return self.correction

    def _pull(self, side: str, q) -> float:
        """Return the mean hand force [N] of the last step against the hip's forward axis."""
        chart, data = self.biped[side], self._data[side]
        update_frames(chart, data, q)
        force = np.array(self._pull_force) / self._pull_ticks
        return -float(force @ hip_forward(chart, data))

    def __call__(self, side: str, q, dq, force) -> Command:
        """
        Evaluate the law at the chart state (q, dq) of ``side``.

        With the measured hand force [N, odom axes].
        """
        return self.finish(self.prepare(side, q, dq), force)

    def prepare(self, side: str, q, dq) -> Prepared:
        """
        Compute everything of the law that does not depend on the hand force.

        That is nearly all of its cost, so that a node can evaluate it while the force is still on
        its way.
        """
        if self._kernel is not None:
            return self._prepare_compiled(side, q, dq)
        q, dq = as_vector("q", q, NQ), as_vector("dq", dq, NQ)
        if side != self.side:
            self.start_step(side, q, dq)
        gait, gains = self.gait, self.gains
        chart, data = self.biped[side], self._data[side]
        th, dth = theta(q), theta_rate(dq)
        s = gait.phase(th)
        ds = 1.0 / (gait.theta_minus - gait.theta_plus)

        h_d, h_d_s, h_d_ss = self._leg[side](s)
        h_c, h_c_1, h_c_2 = self.correction(th)
        slope_l = h_d_s * ds + h_c_1
        curve_l = h_d_ss * ds * ds + h_c_2
        h_m, h_m_s, h_m_ss = self._arm[side](s)
        slope_m, curve_m = h_m_s * ds, h_m_ss * ds * ds
        hand, jac_hand, drift_hand = hand_in_shoulder(self.biped.params, q[ARM], dq[ARM])

        y = np.concatenate([q[LEG_ACTUATED] - h_d - h_c, hand - h_m])
        slopes = np.concatenate([slope_l, slope_m])
        jac = np.zeros((10, NQ))
        jac[np.arange(7), LEG_ACTUATED] = 1.0
        jac[7:, ARM] = jac_hand
        jac -= np.outer(slopes, THETA_GRADIENT)
        dy = jac @ dq
        drift = np.concatenate([-curve_l * dth * dth, drift_hand - curve_m * dth * dth])

        m_inv = pin.computeMinverse(chart.model, data, q)   # the binding returns it whole
        bias = pin.nonLinearEffects(chart.model, data, q, dq).copy()
        hand_jac = pin.computeFrameJacobian(chart.model, data, q, chart.frame["hand"], LWA)
        # The Jacobian's kinematic pass placed the joints (not the frames); the torso's
        # orientation is its joint's.
        torso = data.oMi[self._torso_joint[side]].rotation.copy(order="K")
        jm = jac @ m_inv
        if self.condition_every and self._calls % self.condition_every == 0:
            self._condition = float(np.linalg.cond(jm[:, 2:]))
        self._calls += 1
        v_legs = -(gains.N_l / gains.eps_l) * dy[:7] - (gains.K_l / gains.eps_l ** 2) * y[:7]
        terms = np.empty(PREPARED_SIZE)
        for name, value in (("y", y), ("dy", dy), ("drift", drift), ("bias", bias),
                            ("hand_force_map", hand_jac[:3].T), ("torso", torso), ("jm", jm),
                            ("v_legs", v_legs),
                            ("arm_damping", (gains.N_m / gains.eps_m) * dy[7:]),
                            ("arm_stiffness", (gains.K_m / gains.eps_m ** 2) * y[7:])):
            _term(terms, name)[...] = value
        terms[_SCALAR_TERMS["theta"]], terms[_SCALAR_TERMS["s"]] = th, s
        return Prepared.of_terms(side, terms, self._condition)

    def _prepare_compiled(self, side: str, q, dq) -> Prepared:
        if side != self.side:         # checked first, so that beta is never set from bad input
            self.start_step(side, as_vector("q", q, NQ), as_vector("dq", dq, NQ))
        try:
            kernel = self._kernel[side]
            if self._kernel_correction.get(side) is not self.correction:
                c = self.correction
                kernel.set_correction(c.theta_start, c.theta_mid, c.a, c.b, c.c)
                self._kernel_correction[side] = c
            terms = kernel.law_prepare(q, dq)
        except (TypeError, ValueError):
            as_vector("q", q, NQ), as_vector("dq", dq, NQ)     # names what is wrong
            raise
        if self.condition_every and self._calls % self.condition_every == 0:
            self._condition = float(np.linalg.cond(_term(terms, "jm")[:, 2:]))
        self._calls += 1
        return Prepared.of_terms(side, terms, self._condition)

    def finish(self, prepared: Prepared, force) -> Command:
        """Return the law's torques once the hand force [N, odom axes] is known."""
        p = prepared
        if self._kernel is not None:
            try:
                inputs = self._kernel[p.side].law_finish(p.terms, force)
            except ValueError as err:
                as_vector("force", force, 3)                    # names what is wrong
                raise np.linalg.LinAlgError(str(err)) from None
            u, torques = inputs[:10], inputs[10:10 + NJ]
            over = inputs[11 + NJ:] if inputs[10 + NJ] else ()
        else:
            force = as_vector("force", force, 3)
            bias = p.bias - p.hand_force_map @ force
            force_torso = p.torso.T @ force
            v = np.concatenate([
                p.v_legs, (force_torso - p.arm_damping - p.arm_stiffness) / self.gains.M_m])
            u = solve(p.decoupling, v - p.drift + p.jm @ bias)
            torques = joint_torques(p.side, u)
            over = np.abs(torques) > self._torque_limits
            over = over if over.any() else ()
        governed = self._govern_arm(p, u)
        if governed is not None:
            u = governed
            torques = joint_torques(p.side, u)
            over = np.abs(torques) > self._torque_limits
        if self.gait.pull_lean is not None:     # the paper's law does no more than it did
            self._pull_force[0] += float(force[0])
            self._pull_force[1] += float(force[1])
            self._pull_ticks += 1
        saturated = tuple(n for n, o in zip(PHYSICAL_JOINTS, over) if o)
        return Command(
            u=u, joint_torques=torques, y=p.y, dy=p.dy, theta=p.theta, s=p.s,
            condition=p.condition, saturated=saturated)

    def _govern_arm(self, p: Prepared, u: np.ndarray):
        """
        Return u with the arm's v_m changed so no arm input exceeds its share, or None.

        u is linear in v (``L_g L_f h u = v - L_f^2 h + ...``): the change of v_m that brings
        the arm inputs to the share of their limits, where they were beyond it, is the one
        the arm block of (L_g L_f h)^-1 maps to that change of the arm inputs.
        """
        limits = self._arm_limits
        if limits is None:
            return None
        # Checked on Python floats: the governor looks at every tick and rarely acts.
        if all(abs(t) <= limit for t, limit in zip(u[7:10].tolist(), self._arm_limit_list)):
            return None
        arm = u[7:10]
        held = np.clip(arm, -limits, limits)
        columns = np.linalg.solve(p.decoupling, np.eye(10)[:, 7:10])   # of (L_g L_f h)^-1
        return u + columns @ np.linalg.solve(columns[7:10], held - arm)
