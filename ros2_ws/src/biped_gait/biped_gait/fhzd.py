"""
The forced hybrid zero dynamics (FHZD, paper 19 and 27): the closed loop on y_l = 0.

After every impact the controller's correction term makes the leg outputs and their rates
zero (``HZDController.start_step``), and the law keeps ``y_l'' = v_l(0, 0) = 0``, so the
full closed loop stays *exactly* on the zero dynamics for the whole step. There the state
is ``z = (q_z, dq_z)`` (10,) with

    q_z = (q1, theta, q10, q11, q12)        yaw, stance-line angle, arm       [rad]

and the rest of q is the lift Phi(z):

    q_a = q3..q9 = h_bar(theta) = h_d(s(theta)) + h_c(theta, beta)
    q2 = -theta - q4 / 2                     (theta = -q2 - q4/2)

so ``dq = A(z) dq_z`` and ``ddq = A(z) ddq_z + b(z, dq_z)``: the theta column of A holds
``h_bar' = dh_bar/dtheta`` (and ``-1 - h_bar_4'/2`` for q2), b holds ``h_bar'' theta'^2``.
Five equations fix ``ddq_z`` (27):

- the unactuated rows q1, q2 of ``D ddq + H = B u + J_E^T F_e``, where ``B u`` has no
  entry: ``D[0:2] A ddq_z = (J_E^T F_e)[0:2] - (D b + H)[0:2]`` (``D b + H`` is one RNEA
  with acceleration b);
- the arm's impedance (10) exactly as the law imposes it, with the force rotated into the
  torso axes of y_m: ``J_p ddq_m - h_m' ddtheta = v_m - drift_p + h_m'' theta'^2``,
  ``v_m = (R_torso^T F_e - N_m/eps_m dy_m - K_m/eps_m^2 y_m) / M_m``.

:meth:`ForcedZeroDynamics.step` integrates these (DOP853) to the foot strike of the lifted
state and applies the full impact map: the same :class:`StepOutcome` as the full model's
step (``step_map.FullModel``), much faster because the reduced flow does not carry the
stiff leg-output error dynamics (``eps_l = 0.007``) that hold the full-model integrator to
small steps. :class:`Reduced` is that step behind the ``StepMap`` interface, so
``poincare``'s ``jacobian``, ``fixed_point`` and the rest run on it.
"""
from __future__ import annotations

from dataclasses import dataclass
import math

from biped_controller.core.correction import Correction
from biped_controller.core.gait import Gait
from biped_controller.core.law import Gains, HZDController
from biped_description.arm import hand_in_shoulder
from biped_description.kinematics import swing_foot_height, theta, theta_rate
from biped_description.model import Biped, check_side, NQ, other_side, SIDES
from biped_gait.step_map import STEP_TOLERANCE, StepMap, StepOutcome
from biped_sim.core.impact import impact_map
import numpy as np
import pinocchio as pin
from scipy.integrate import solve_ivp
from scipy.linalg import lapack

#: Size of q_z = (q1, theta, q10, q11, q12); z = (q_z, dq_z) has twice as many entries.
NZ = 5
# Chart indices as slices (model.LEG_ACTUATED = 2..8 and model.ARM = 9..11 are contiguous;
# slicing is several times cheaper than index arrays in a function called ~300 times a step).
_LEG = slice(2, 9)
_ARM = slice(9, 12)
_PITCH, _KNEE = 1, 3
_KNEE_IN_LEG = _KNEE - _LEG.start


def reduce(x: np.ndarray) -> np.ndarray:
    """Reduce a chart state x = (q, dq) (24,) to z = (q1, theta, q_m, dq1, dtheta, dq_m) (10,)."""
    q, dq = x[:NQ], x[NQ:]
    return np.array([q[0], theta(q), q[9], q[10], q[11],
                     dq[0], theta_rate(dq), dq[9], dq[10], dq[11]])


def power_coefficients(alpha: np.ndarray, theta_plus: float, theta_minus: float) -> np.ndarray:
    """
    Convert degree-3 Bezier coefficients in s to polynomial coefficients in theta.

    The Bezier coefficients (n, 4) become polynomial coefficients (n, 4) in
    ``w = theta - theta_plus`` [rad], lowest power first: ``h = sum_k c_k w^k``.
    """
    a0, a1, a2, a3 = np.asarray(alpha, dtype=float).T
    in_s = np.stack([a0, 3.0 * (a1 - a0), 3.0 * (a0 - 2.0 * a1 + a2),
                     a3 - 3.0 * a2 + 3.0 * a1 - a0], axis=1)
    ds = 1.0 / (theta_minus - theta_plus)
    return in_s * ds ** np.arange(4)


class _Outputs:
    """
    The outputs and their first two theta-derivatives, all by one matrix product.

    h_bar = h_d + h_c (7 legs) and h_m (3 arm) come from one (10, 6) @ (6, 3) product: rows
    of the product are outputs, columns (value, d/dtheta, d2/dtheta2).

    The first four columns of the coefficients are ``power_coefficients`` of the gait's
    Bezier polynomials in ``theta - theta_plus``; the last two hold the correction's
    ``(a, b)`` of ``h_c = (a + b w_c) (1 - sigma)^4`` (``Correction``; zero for the arm).
    """

    def __init__(self, gait: Gait, side: str):
        self.theta_plus = gait.theta_plus
        self.coefficients = np.zeros((10, 7))
        self.coefficients[:7, :4] = power_coefficients(gait.leg_alpha(side), gait.theta_plus,
                                                       gait.theta_minus)
        self.coefficients[7:, :4] = power_coefficients(gait.arm_alpha(side), gait.theta_plus,
                                                       gait.theta_minus)
        self.theta_start, self.span = 0.0, 1.0

    def set_correction(self, correction: Correction) -> None:
        self.coefficients[:7, 4] = correction.a
        self.coefficients[:7, 5] = correction.b
        self.coefficients[:7, 6] = correction.c
        self.theta_start = correction.theta_start
        self.span = correction.theta_mid - correction.theta_start

    def __call__(self, th: float) -> np.ndarray:
        """(10, 3): (value, first, second theta-derivative) of h_bar (rows 0-6), h_m (7-9)."""
        w = th - self.theta_plus
        w2 = w * w
        w_c = th - self.theta_start
        sigma = w_c / self.span
        if sigma < 1.0:       # (1 - sigma)^4 and its derivatives, as in Correction
            r = 1.0 - sigma
            g = r ** 4
            dg = -4.0 * r ** 3 / self.span
            ddg = 12.0 * r * r / (self.span * self.span)
        else:
            g = dg = ddg = 0.0
        basis = np.array([[1.0, 0.0, 0.0],
                          [w, 1.0, 0.0],
                          [w2, 2.0 * w, 2.0],
                          [w2 * w, 3.0 * w2, 6.0 * w],
                          [g, dg, ddg],
                          [w_c * g, g + w_c * dg, 2.0 * dg + w_c * ddg],
                          [w_c * w_c * g, 2.0 * w_c * g + w_c * w_c * dg,
                           2.0 * g + 4.0 * w_c * dg + w_c * w_c * ddg]])
        return self.coefficients @ basis


@dataclass(frozen=True)
class ReducedStep:
    """
    One step of the FHZD.

    t [s] (n,) and z (n, 10) at the solver's points; t_impact [s]; z_minus (10,) and the
    lifted pre-impact state q_minus, dq_minus [rad, rad/s]; outcome: the post-impact state
    in the next chart (what ``FullModel.step`` returns); correction: the step's beta;
    evaluations: of the reduced vector field; impulse [N s]: the ground's on the new stance
    foot at the strike (odom axes); dense: z(t) between 0 and t_impact, if asked for.
    """

    t: np.ndarray
    z: np.ndarray
    t_impact: float
    z_minus: np.ndarray
    q_minus: np.ndarray
    dq_minus: np.ndarray
    outcome: StepOutcome
    correction: Correction
    evaluations: int
    impulse: np.ndarray
    dense: object = None


class ForcedZeroDynamics:
    """
    The FHZD of one gait under the law ``HZDController(biped, gait, gains)``.

    Stateful like the controller: :meth:`start_step` takes a post-impact chart state and
    sets the side and the correction's beta (by the controller's own ``start_step``, so beta
    is bit-for-bit the one the full closed loop uses); :meth:`lift`, :meth:`acceleration`
    and the rest then work in that step. Pinocchio data and work arrays are made once and
    reused, so one instance is not for concurrent use.

    fast: evaluate the reduced vector field on the compiled chart kernels (the law's own,
    ``biped_description.kernels``); False runs the numpy reference below.
    """

    def __init__(self, biped: Biped, gait: Gait, gains: Gains = Gains(), fast: bool = True):
        self.biped, self.gait, self.gains = biped, gait, gains
        self._controller = HZDController(biped, gait, gains, condition_every=0, fast=fast)
        self._kernels = self._controller.kernels
        self._data = {side: biped[side].model.createData() for side in SIDES}
        self._data_ext = {side: biped[side].model_ext.createData() for side in SIDES}
        self._outputs = {side: _Outputs(gait, side) for side in SIDES}
        # The torso's orientation, read as the law reads it: off base_link's parent joint.
        self._torso_joint = {side: biped[side].model.frames[biped[side].frame["base_link"]]
                             .parentJoint for side in SIDES}
        self._hand = {side: biped[side].frame["hand"] for side in SIDES}
        # Arm impedance (10) as the law's v_m: per unit of M_m.
        self._arm_damping = gains.N_m / gains.eps_m
        self._arm_stiffness = gains.K_m / gains.eps_m ** 2
        self._q = np.zeros(NQ)
        self._dq = np.zeros(NQ)
        self._a_theta = np.zeros(NQ)           # dq/dtheta on the zero dynamics: A's column 2
        self._b = np.zeros(NQ)                 # ddq - A ddq_z
        self._arm_rows = np.zeros((3, 3))      # the arm outputs' (value, first, second)
        self._system = np.zeros((NZ, NZ))
        self._rhs = np.zeros(NZ)
        self._evaluations = 0
        self.side = None
        self.correction = None

    # -- the step's beta and the lift --------------------------------------------------------
    def start_step(self, side: str, x: np.ndarray) -> np.ndarray:
        """
        Set beta from a post-impact state x = (q, dq) (24,) of ``side``'s chart.

        Return its reduced state z (10,).
        """
        side = check_side(side)
        x = np.asarray(x, dtype=float)
        self.correction = c = self._controller.start_step(side, x[:NQ], x[NQ:])
        self._outputs[side].set_correction(c)
        if self._kernels is not None:
            self._kernels[side].set_correction(c.theta_start, c.theta_mid, c.a, c.b, c.c)
        self.side = side
        return reduce(x)

    def _lift_in_place(self, z: np.ndarray) -> None:
        """
        Fill the work arrays with the lift at z.

        The arrays are q, dq, a_theta = dq/dtheta, b = ddq - A ddq_z and the arm outputs.
        """
        q, dq, a_theta, b = self._q, self._dq, self._a_theta, self._b
        th, dth = z[1], z[6]
        outputs = self._outputs[self.side](th)
        q[0] = z[0]
        q[_LEG] = outputs[:7, 0]
        q[_PITCH] = -th - 0.5 * q[_KNEE]
        q[_ARM] = z[2:5]
        a_theta[_LEG] = outputs[:7, 1]
        a_theta[_PITCH] = -1.0 - 0.5 * a_theta[_KNEE]
        np.multiply(a_theta, dth, out=dq)      # a_theta is zero at q1 and the arm
        dq[0] = z[5]
        dq[_ARM] = z[7:10]
        np.multiply(outputs[:7, 2], dth * dth, out=b[_LEG])
        b[_PITCH] = -0.5 * b[_KNEE]
        self._arm_rows = outputs[7:]

    def lift(self, z: np.ndarray):
        """Phi: the chart state (q, dq) [rad, rad/s] on the zero dynamics at z (10,)."""
        self._lift_in_place(np.asarray(z, dtype=float))
        return self._q.copy(), self._dq.copy()

    def acceleration(self, z: np.ndarray, force: np.ndarray) -> np.ndarray:
        """
        Return ddq_z = (ddq1, ddtheta, ddq_m) (5,) [rad/s^2] at z under a hand force.

        The hand force is (3,) [N, odom axes]. The compiled path leaves the lift's work
        arrays as they were.
        """
        self._evaluations += 1
        if self._kernels is not None:
            try:
                return self._kernels[self.side].fhzd_acceleration(z, force)
            except ValueError as err:
                raise np.linalg.LinAlgError(f"{err} at z = {z}") from None
        self._lift_in_place(z)
        side = self.side
        model, data = self.biped[side].model, self._data[side]
        q, dq, a_theta = self._q, self._dq, self._a_theta
        dth = z[6]
        system, rhs = self._system, self._rhs

        # Rows q1, q2 of D q'' + H = J_E^T F (no input on them). The WORLD convention makes
        # crba place the joints (data.oMi) as well; only its upper triangle is relied on.
        mass = pin.crba(model, data, q, pin.Convention.WORLD)
        system[0, 0] = mass[0, 0]
        system[1, 0] = mass[0, 1]
        system[0, 1] = mass[0] @ a_theta
        system[1, 1] = mass[1, 1:] @ a_theta[1:]       # a_theta[0] = 0
        system[0:2, 2:] = mass[0:2, 9:12]
        fx, fy, fz = force.tolist()
        forced = fx != 0.0 or fy != 0.0 or fz != 0.0
        if forced:
            torso_force = data.oMi[self._torso_joint[side]].rotation.T @ force
            # (J_E^T F) at q1, q2: both joints turn about axes through the stance foot (the
            # origin), odom z and the yawed y axis, so each entry is axis . (p_E x F).
            px, py, pz = pin.updateFramePlacement(model, data,
                                                  self._hand[side]).translation.tolist()
            mx, my, mz = py * fz - pz * fy, pz * fx - px * fz, px * fy - py * fx
            yaw = float(z[0])
            c_yaw, s_yaw = math.cos(yaw), math.sin(yaw)
        bias = pin.rnea(model, data, q, dq, self._b)   # D b + C dq + G
        rhs[0] = -bias[0]
        rhs[1] = -bias[1]
        if forced:
            rhs[0] += mz
            rhs[1] += c_yaw * my - s_yaw * mx

        # The arm outputs obey the law's impedance: y_m'' = v_m.
        dz_m = z[7:10]
        hand, jac_hand, drift_hand = hand_in_shoulder(self.biped.params, z[2:5], dz_m)
        arm = self._arm_rows
        dy_m = jac_hand @ dz_m - arm[:, 1] * dth
        v_m = -self._arm_damping * dy_m - self._arm_stiffness * (hand - arm[:, 0])
        if forced:
            v_m += torso_force
        system[2:, 1] = -arm[:, 1]
        system[2:, 2:] = jac_hand
        rhs[2:] = v_m / self.gains.M_m - drift_hand + arm[:, 2] * (dth * dth)
        _, _, ddq_z, info = lapack.dgesv(system, rhs)
        if info != 0:
            raise np.linalg.LinAlgError(f"FHZD: singular reduced mass matrix at z = {z}")
        return ddq_z

    def full_acceleration(self, z: np.ndarray, force: np.ndarray) -> np.ndarray:
        """Return ddq (12,) [rad/s^2] of the lifted state: ``A ddq_z + b``."""
        z = np.asarray(z, dtype=float)
        ddq_z = self.acceleration(z, np.asarray(force, dtype=float))
        self._lift_in_place(z)
        ddq = self._b + self._a_theta * ddq_z[1]
        ddq[0] += ddq_z[0]
        ddq[_ARM] += ddq_z[2:]
        return ddq

    def swing_height(self, z: np.ndarray) -> float:
        """p_v of guard (5) at the lifted configuration [m]."""
        self._lift_in_place(z)
        return swing_foot_height(self.biped[self.side], self._data[self.side], self._q)

    # -- one step ----------------------------------------------------------------------------
    def step(self, side: str, x: np.ndarray, force=np.zeros(3), t_max: float = 3.0,
             tolerance: float = STEP_TOLERANCE, dense: bool = False) -> ReducedStep:
        """
        Integrate the FHZD over one step, then apply the full impact map.

        The step runs from post-impact state x (24,) of ``side``'s chart to the foot strike,
        with a constant hand force (3,) [N, odom].

        The integration (DOP853, relative and absolute ``tolerance``) and the strike (the
        solver's event finder on p_v of the lifted state, downward) are those of
        ``simulate_step`` in ``FullModel.step``.
        """
        force = np.array(force, dtype=float)
        if force.shape != (3,):
            raise ValueError(f"force: expected shape (3,), got {force.shape}")
        z0 = self.start_step(side, x)
        self._evaluations = 0

        def derivative(_t, z):
            return np.concatenate([z[NZ:], self.acceleration(z, force)])

        def strike(_t, z):
            return self.swing_height(z)

        strike.terminal = True
        strike.direction = -1.0
        solution = solve_ivp(derivative, (0.0, t_max), z0, method="DOP853",
                             rtol=tolerance, atol=tolerance, events=strike,
                             dense_output=dense)
        if solution.status == -1:
            raise RuntimeError(f"FHZD integration failed: {solution.message}")
        if solution.status != 1:
            raise ValueError(f"no foot strike within {t_max} s")
        t_impact = float(solution.t_events[0][0])
        z_minus = solution.y_events[0][0]
        q_minus, dq_minus = self.lift(z_minus)
        chart, landing = self.biped[self.side], self.biped[other_side(self.side)]
        result = impact_map(chart, landing, self._data[self.side], self._data_ext[self.side],
                            q_minus, dq_minus, np.zeros(3))
        outcome = StepOutcome(np.r_[result.q, result.dq], other_side(self.side), t_impact,
                              result.p_stance)
        return ReducedStep(solution.t, solution.y.T, t_impact, z_minus, q_minus, dq_minus,
                           outcome, self.correction, self._evaluations, result.impulse,
                           solution.sol)


class Reduced(StepMap):
    """
    The step map on the FHZD: the outcome of :meth:`ForcedZeroDynamics.step`.

    The same map as ``FullModel``'s to about 1e-9, much faster (docs/performance.md). It holds one
    ForcedZeroDynamics (building one costs about as much as ten vector-field evaluations),
    so one instance is not for concurrent use.
    """

    def __init__(self, biped: Biped, gait: Gait, gains: Gains = Gains(), fast: bool = True):
        super().__init__(biped, gait, gains)
        self.dynamics = ForcedZeroDynamics(biped, gait, gains, fast=fast)

    def step(self, side: str, x: np.ndarray, force=np.zeros(3),
             t_max: float = 3.0) -> StepOutcome:
        return self.dynamics.step(side, x, force, t_max).outcome
