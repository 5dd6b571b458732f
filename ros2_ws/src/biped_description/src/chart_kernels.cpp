// The 1 kHz path of one support chart in compiled code, over Pinocchio's C++ API.
//
// Each function is the same sequence of operations as its numpy reference, named beside it,
// without Python's per-call overhead:
//   tick, flow, end_of_tick,       biped_sim.core.integrator.HybridPlant (rk4), flow.py,
//   swing_height                   ground.py, guard.py
//   law_prepare, law_finish        biped_controller.core.law.HZDController
//   sensors                        biped_sim.core.sensors.measure
//   chart_state                    biped_controller.core.reconstruction.state_from_sensors
//   fhzd_acceleration              biped_gait.fhzd.ForcedZeroDynamics.acceleration
// Rounding differs from the reference where ABA runs in Pinocchio's world convention (the
// reference's is local), where D^-1 comes from a Cholesky solve of the mass matrix (the
// reference calls computeMinverse) and where Eigen sums in another order; the equivalence
// tests (tests/test_compiled_path.py) bound the difference.
#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/kinematics.hpp>

#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <tuple>

namespace py = pybind11;
using pinocchio::Data;
using pinocchio::Model;
using Vec = Eigen::VectorXd;
using Mat = Eigen::MatrixXd;
using RowMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using VecRef = Eigen::Ref<const Eigen::VectorXd>;

namespace {

constexpr int NQ = 12;
constexpr int NX = 2 * NQ;
constexpr int N_LEG = 7;    // q3..q9
constexpr int N_ARM = 3;    // q10..q12
constexpr int N_OUT = N_LEG + N_ARM;
constexpr auto LWA = pinocchio::LOCAL_WORLD_ALIGNED;

// Offsets of the law's prepared terms in one flat buffer (row-major matrices); the Python
// side (biped_controller.core.law) views it with the same layout (PREPARED_LAYOUT).
constexpr int P_Y = 0, P_DY = P_Y + N_OUT, P_DRIFT = P_DY + N_OUT, P_BIAS = P_DRIFT + N_OUT,
              P_HAND = P_BIAS + NQ, P_TORSO = P_HAND + NQ * 3, P_JM = P_TORSO + 9,
              P_VLEGS = P_JM + N_OUT * NQ, P_DAMP = P_VLEGS + N_LEG, P_STIFF = P_DAMP + N_ARM,
              P_THETA = P_STIFF + N_ARM, P_S = P_THETA + 1, P_SIZE = P_S + 1;

void check_size(const char *name, const VecRef &v, int n) {
  if (v.size() != n)
    throw py::value_error(std::string(name) + ": expected " + std::to_string(n) +
                          " elements, got " + std::to_string(v.size()));
}

// kinematics.zyx_angles: (yaw, pitch, roll) with rotation = Rz(yaw) Ry(pitch) Rx(roll).
Eigen::Vector3d zyx_angles(const Eigen::Matrix3d &r) {
  return {std::atan2(r(1, 0), r(0, 0)), std::atan2(-r(2, 0), std::hypot(r(0, 0), r(1, 0))),
          std::atan2(r(2, 1), r(2, 2))};
}

// kinematics.zyx_rate_matrix: omega = E d(yaw, pitch, roll)/dt.
Eigen::Matrix3d zyx_rate_matrix(const Eigen::Vector3d &angles) {
  const double cy = std::cos(angles[0]), sy = std::sin(angles[0]);
  const double cp = std::cos(angles[1]), sp = std::sin(angles[1]);
  Eigen::Matrix3d e;
  e << 0.0, -sy, cy * cp, 0.0, cy, sy * cp, 1.0, 0.0, -sp;
  return e;
}

Eigen::Matrix3d rotation_x(double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  Eigen::Matrix3d r;
  r << 1.0, 0, 0, 0, c, -s, 0, s, c;
  return r;
}

Eigen::Matrix3d rotation_y(double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  Eigen::Matrix3d r;
  r << c, 0, s, 0, 1.0, 0, -s, 0, c;
  return r;
}

void check_finite(const char *name, const VecRef &v) {
  if (!v.allFinite()) throw py::value_error(std::string(name) + ": not finite");
}

// A degree-3 Bezier polynomial per output row: bezier.Cubic.
struct Cubic {
  RowMat alpha, first, second;
  Cubic() = default;
  explicit Cubic(const RowMat &a) : alpha(a), first(a.rows(), 3), second(a.rows(), 2) {
    if (a.cols() != 4) throw py::value_error("Cubic: expected 4 coefficients per output");
    for (int k = 0; k < 3; ++k) first.col(k) = 3.0 * (a.col(k + 1) - a.col(k));
    for (int k = 0; k < 2; ++k)
      second.col(k) = 6.0 * ((a.col(k + 2) - a.col(k + 1)) - (a.col(k + 1) - a.col(k)));
  }
  void operator()(double s, Vec &value, Vec &d1, Vec &d2) const {
    const double r = 1.0 - s;
    Eigen::Vector4d b0(r * r * r, 3.0 * s * r * r, 3.0 * s * s * r, s * s * s);
    Eigen::Vector3d b1(r * r, 2.0 * s * r, s * s);
    Eigen::Vector2d b2(r, s);
    value = alpha * b0;
    d1 = first * b1;
    d2 = second * b2;
  }
};

// A Pinocchio model rebuilt from its description (biped_description.kernels.describe): the
// same joints, placements, inertias and frames, so the same numbers as the Python model.
Model build_model(const py::dict &description) {
  Model model;
  for (const auto &item : description["joints"]) {
    const auto joint = item.cast<py::tuple>();
    const auto kind = joint[0].cast<std::string>();
    const auto parent = joint[1].cast<pinocchio::JointIndex>();
    const pinocchio::SE3 placement(joint[2].cast<Eigen::Matrix3d>(),
                                   joint[3].cast<Eigen::Vector3d>());
    const auto name = joint[4].cast<std::string>();
    if (kind == "JointModelRX")
      model.addJoint(parent, pinocchio::JointModelRX(), placement, name);
    else if (kind == "JointModelRY")
      model.addJoint(parent, pinocchio::JointModelRY(), placement, name);
    else if (kind == "JointModelRZ")
      model.addJoint(parent, pinocchio::JointModelRZ(), placement, name);
    else if (kind == "JointModelTranslation")
      model.addJoint(parent, pinocchio::JointModelTranslation(), placement, name);
    else
      throw py::value_error("ChartKernel: unsupported joint " + kind);
  }
  std::size_t i = 0;
  for (const auto &item : description["inertias"]) {
    const auto inertia = item.cast<py::tuple>();
    if (i >= model.inertias.size()) throw py::value_error("ChartKernel: too many inertias");
    model.inertias[i++] = pinocchio::Inertia(
        inertia[0].cast<double>(), inertia[1].cast<Eigen::Vector3d>(),
        pinocchio::Symmetric3(inertia[2].cast<Eigen::Matrix3d>()));
  }
  for (const auto &item : description["frames"]) {
    const auto frame = item.cast<py::tuple>();
    model.addFrame(pinocchio::Frame(
        frame[0].cast<std::string>(), frame[1].cast<pinocchio::JointIndex>(),
        frame[2].cast<pinocchio::FrameIndex>(),
        pinocchio::SE3(frame[3].cast<Eigen::Matrix3d>(), frame[4].cast<Eigen::Vector3d>()),
        static_cast<pinocchio::FrameType>(frame[5].cast<int>())));
  }
  const auto gravity = description["gravity"].cast<Eigen::Matrix<double, 6, 1>>();
  model.gravity = pinocchio::Motion(gravity.head<3>(), gravity.tail<3>());
  model.armature = description["armature"].cast<Vec>();
  return model;
}

class ChartKernel {
 public:
  // to_chart: the map of physical joint torques to chart inputs (10, NJ), joints.PHYSICAL_TO_CHART.
  ChartKernel(const py::dict &model, const py::dict &model_ext, int hand_frame,
              int swing_sole, int swing_shin, int base_frame, int torso_joint,
              const RowMat &to_chart)
      : hand_(hand_frame), swing_sole_(swing_sole), swing_shin_(swing_shin), base_(base_frame),
        torso_(torso_joint), to_chart_(to_chart) {
    if (to_chart.rows() != N_OUT)
      throw py::value_error("ChartKernel: expected a torque map of 10 rows");
    model_ = build_model(model);
    model_ext_ = build_model(model_ext);
    if (model_.nq != NQ || model_ext_.nq != NQ + 3)
      throw py::value_error("ChartKernel: expected a 12-DOF chart and its 15-DOF twin");
    data_ = Data(model_);
    data_ext_ = Data(model_ext_);
    jac_ = pinocchio::Data::Matrix6x::Zero(6, NQ);
  }

  // -- the plant -------------------------------------------------------------------------
  // held_state_derivative: (dq, ABA(q, dq, B u + J_E^T F)).
  void derivative(const Vec &x, const Vec &tau_u, const Eigen::Vector3d &force, Vec &out) {
    q_ = x.head<NQ>();
    dq_ = x.tail<NQ>();
    out.head<NQ>() = dq_;
    out.tail<NQ>() = aba(q_, dq_, forces(tau_u, force));
  }

  Vec flow(const VecRef &x0, const VecRef &tau_u, const VecRef &force, double duration,
           int substeps) {
    check_size("x", x0, NX);
    check_size("tau_u", tau_u, NQ);
    check_size("force", force, 3);
    Vec x = x0;
    if (duration <= 0.0) return x;
    const Vec tau = tau_u;
    const Eigen::Vector3d f = force;
    const double h = duration / substeps;
    Vec k1(NX), k2(NX), k3(NX), k4(NX);
    for (int i = 0; i < substeps; ++i) {
      derivative(x, tau, f, k1);
      derivative(x + 0.5 * h * k1, tau, f, k2);
      derivative(x + 0.5 * h * k2, tau, f, k3);
      derivative(x + h * k3, tau, f, k4);
      x = x + (h / 6.0) * (((k1 + 2.0 * k2) + 2.0 * k3) + k4);
    }
    return x;
  }

  // _end_of_tick: ground reaction [N], swing foot and hip heights [m].
  std::tuple<Eigen::Vector3d, double, double> end_of_tick(const VecRef &x, const VecRef &tau_u,
                                                          const VecRef &force) {
    check_size("x", x, NX);
    check_size("tau_u", tau_u, NQ);
    check_size("force", force, 3);
    q_ = x.head<NQ>();
    dq_ = x.tail<NQ>();
    const Eigen::Vector3d f = force;
    const Vec tau_u_copy = tau_u;
    const Vec ddq = aba(q_, dq_, forces(tau_u_copy, f));
    Vec q_e = Vec::Zero(NQ + 3), dq_e = Vec::Zero(NQ + 3), ddq_e = Vec::Zero(NQ + 3);
    q_e.tail<NQ>() = q_;
    dq_e.tail<NQ>() = dq_;
    ddq_e.tail<NQ>() = ddq;
    const Vec tau_e = pinocchio::rnea(model_ext_, data_ext_, q_e, dq_e, ddq_e);
    const Eigen::Vector3d grf = tau_e.head<3>() - f;
    pinocchio::framesForwardKinematics(model_, data_, q_);
    return {grf, data_.oMf[swing_sole_].translation()[2], data_.oMf[base_].translation()[2]};
  }

  // One tick's flow and end-of-tick terms from the physical joint torques (NJ,) [N m]:
  // (x_end, ground reaction [N], swing foot height, hip height [m]) as one array (29,).
  Vec tick(const VecRef &x, const VecRef &joint_torques, const VecRef &force, double dt,
           int substeps) {
    if (joint_torques.size() != to_chart_.cols())
      throw py::value_error("tick: expected a torque for each physical joint");
    check_finite("joint_torques", joint_torques);
    check_size("force", force, 3);
    check_finite("force", force);
    Vec tau_u = Vec::Zero(NQ);
    tau_u.tail<N_OUT>() = to_chart_ * joint_torques;
    Vec out(NX + 5);
    out.head<NX>() = flow(x, tau_u, force, dt, substeps);
    const auto [grf, swing, hip] = end_of_tick(out.head<NX>(), tau_u, force);
    out.segment<3>(NX) = grf;
    out[NX + 3] = swing;
    out[NX + 4] = hip;
    return out;
  }

  // -- sensing ---------------------------------------------------------------------------
  // biped_sim.core.sensors.measure, relative to the stance foot at p_stance [m]: joint
  // positions and velocities (NJ each), then base_link's and the hand's position, orientation
  // (x, y, z, w; w >= 0), linear and angular velocity in their own axes, as one array.
  Vec sensors(const VecRef &q, const VecRef &dq, const VecRef &p_stance, int swing_ankle) {
    check_size("q", q, NQ);
    check_size("dq", dq, NQ);
    check_size("p_stance", p_stance, 3);
    const long nj = to_chart_.cols();
    if (swing_ankle < 0 || swing_ankle >= nj) throw py::value_error("sensors: swing_ankle");
    Vec out(2 * nj + 2 * 16);
    // joints.joint_states
    out.head(nj) = to_chart_.transpose() * q.tail<N_OUT>();
    out.segment(nj, nj) = to_chart_.transpose() * dq.tail<N_OUT>();
    q_ = q;
    dq_ = dq;
    {
      const Eigen::Ref<const Vec> rq(q_), rdq(dq_);
      pinocchio::forwardKinematics(model_, data_, rq, rdq);
    }
    pinocchio::updateFramePlacements(model_, data_);
    const Eigen::Vector3d angles = zyx_angles(data_.oMf[swing_shin_].rotation());
    const Eigen::Vector3d omega =
        pinocchio::getFrameVelocity(model_, data_, swing_shin_, LWA).angular();
    out[swing_ankle] = -angles[2];
    out[nj + swing_ankle] = -zyx_rate_matrix(angles).partialPivLu().solve(omega)[2];
    long at = 2 * nj;
    for (const auto frame : {base_, hand_}) {
      const auto &pose = data_.oMf[frame];
      const pinocchio::Motion twist = pinocchio::getFrameVelocity(model_, data_, frame, LWA);
      out.segment<3>(at) = pose.translation() + p_stance;
      Eigen::Quaterniond orientation(pose.rotation());
      Eigen::Vector4d xyzw = orientation.coeffs();
      if (xyzw[3] < 0) xyzw = -xyzw;
      out.segment<4>(at + 3) = xyzw;
      out.segment<3>(at + 7) = pose.rotation().transpose() * twist.linear();
      out.segment<3>(at + 10) = pose.rotation().transpose() * twist.angular();
      at += 16;   // 3 + 4 + 3 + 3 and three spare: a fixed stride the Python side slices
    }
    return out;
  }

  // biped_controller.core.reconstruction.state_from_sensors once the side is known: (q, dq)
  // (24,) from the joint encoders (NJ each) and base_link's pose and twist (odometry: the
  // twist in base_link axes). The base's position and linear velocity are only checked.
  Vec chart_state(const VecRef &joint_positions, const VecRef &joint_velocities,
                  const VecRef &base_position, const Eigen::Matrix3d &base_rotation,
                  const VecRef &base_linear_velocity, const VecRef &base_angular_velocity) {
    const long nj = to_chart_.cols();
    check_size("joint_positions", joint_positions, nj);
    check_size("joint_velocities", joint_velocities, nj);
    check_size("base_position", base_position, 3);
    check_size("base_linear_velocity", base_linear_velocity, 3);
    check_size("base_angular_velocity", base_angular_velocity, 3);
    for (const auto *v : {&joint_positions, &joint_velocities, &base_position,
                          &base_linear_velocity, &base_angular_velocity})
      check_finite("chart_state", *v);
    if (!base_rotation.allFinite()) throw py::value_error("chart_state: rotation not finite");
    const Eigen::Vector3d omega = base_rotation * base_angular_velocity;
    Vec q = Vec::Zero(NQ), dq = Vec::Zero(NQ);
    q.tail<N_OUT>() = to_chart_ * joint_positions;
    dq.tail<N_OUT>() = to_chart_ * joint_velocities;
    // The stance shin: torso -> hip roll -> hip pitch -> knee (physical order).
    const Eigen::Matrix3d shin = ((base_rotation * rotation_x(-q[5])) * rotation_y(-q[4])) *
                                 rotation_y(-q[3]);
    q.head<3>() = zyx_angles(shin);
    q_ = q;
    jac_.setZero();
    pinocchio::computeFrameJacobian(model_, data_, q_, base_, LWA, jac_);
    const Eigen::Matrix<double, 3, NQ> angular = jac_.bottomRows<3>();
    const Eigen::Vector3d rhs = omega - angular.rightCols<NQ - 3>() * dq.tail<NQ - 3>();
    dq.head<3>() = angular.leftCols<3>().partialPivLu().solve(rhs);
    Vec out(NX);
    out << q, dq;
    return out;
  }

  double swing_height(const VecRef &q) {
    check_size("q", q, NQ);
    q_ = q;
    pinocchio::framesForwardKinematics(model_, data_, q_);
    return data_.oMf[swing_sole_].translation()[2];
  }

  // -- the forced hybrid zero dynamics ---------------------------------------------------
  // biped_gait.fhzd.ForcedZeroDynamics.acceleration: ddq_z = (ddq1, ddtheta, ddq_m) (5,)
  // [rad/s^2] at z = (q1, theta, q_m, dq1, dtheta, dq_m) (10,) under a hand force [N, odom],
  // on the outputs of set_law and set_correction.
  Vec fhzd_acceleration(const VecRef &z, const VecRef &force) {
    if (!law_set_) throw py::value_error("fhzd_acceleration: set_law first");
    check_size("z", z, 10);
    check_size("force", force, 3);
    const double th = z[1], dth = z[6];
    Vec h_l, h_l_1, h_l_2, h_m, h_m_1, h_m_2;
    leg_outputs(th, h_l, h_l_1, h_l_2);
    const double s = (th - theta_plus_) / (theta_minus_ - theta_plus_);
    const double ds = 1.0 / (theta_minus_ - theta_plus_);
    arm_(s, h_m, h_m_1, h_m_2);
    h_m_1 *= ds;
    h_m_2 *= ds * ds;

    // The lift: q, dq = a_theta dtheta (+ q1, q_m rates), b = ddq - A ddq_z.
    Vec a_theta = Vec::Zero(NQ), b = Vec::Zero(NQ);
    q_[0] = z[0];
    q_.segment<N_LEG>(2) = h_l;
    q_[1] = -th - 0.5 * q_[3];
    q_.segment<3>(9) = z.segment<3>(2);
    a_theta.segment<N_LEG>(2) = h_l_1;
    a_theta[1] = -1.0 - 0.5 * a_theta[3];
    dq_ = a_theta * dth;
    dq_[0] = z[5];
    dq_.segment<3>(9) = z.segment<3>(7);
    b.segment<N_LEG>(2) = h_l_2 * (dth * dth);
    b[1] = -0.5 * b[3];

    {
      const Eigen::Ref<const Vec> rq(q_);
      pinocchio::crba(model_, data_, rq, pinocchio::Convention::WORLD);
    }
    const Mat &mass = data_.M;     // upper triangle
    Eigen::Matrix<double, 5, 5> system;
    Eigen::Matrix<double, 5, 1> rhs;
    system(0, 0) = mass(0, 0);
    system(1, 0) = mass(0, 1);
    system(0, 1) = mass.row(0).dot(a_theta);
    system(1, 1) = mass.row(1).tail<NQ - 1>().dot(a_theta.tail<NQ - 1>());
    system.block<2, 3>(0, 2) = mass.block<2, 3>(0, 9);
    const Eigen::Vector3d f = force;
    const bool forced = f[0] != 0.0 || f[1] != 0.0 || f[2] != 0.0;
    Eigen::Vector3d torso_force = Eigen::Vector3d::Zero();
    double moment_z = 0.0, moment_y = 0.0;
    if (forced) {
      torso_force = data_.oMi[torso_].rotation().transpose() * f;
      pinocchio::updateFramePlacement(model_, data_, hand_);
      const Eigen::Vector3d moment = data_.oMf[hand_].translation().cross(f);
      moment_z = moment[2];
      moment_y = std::cos(z[0]) * moment[1] - std::sin(z[0]) * moment[0];
    }
    {
      const Eigen::Ref<const Vec> rq(q_), rdq(dq_), rb(b);
      const Vec &bias = pinocchio::rnea(model_, data_, rq, rdq, rb);
      rhs[0] = -bias[0] + moment_z;
      rhs[1] = -bias[1] + moment_y;
    }

    // The arm outputs obey the law's impedance: y_m'' = v_m.
    const Eigen::Vector3d dz_m = z.segment<3>(7);
    Eigen::Vector3d hand, drift_hand;
    Eigen::Matrix3d jac_hand;
    hand_in_shoulder(z.segment<3>(2), dz_m, hand, jac_hand, drift_hand);
    const Eigen::Vector3d dy_m = jac_hand * dz_m - h_m_1 * dth;
    Eigen::Vector3d v_m = -(N_m_ / eps_m_) * dy_m - (K_m_ / (eps_m_ * eps_m_)) * (hand - h_m);
    if (forced) v_m += torso_force;
    system.block<3, 1>(2, 1) = -h_m_1;
    system.block<3, 3>(2, 2) = jac_hand;
    rhs.tail<3>() = v_m / M_m_ - drift_hand + h_m_2 * (dth * dth);
    const Eigen::FullPivLU<Eigen::Matrix<double, 5, 5>> lu(system);
    if (!lu.isInvertible()) throw py::value_error("FHZD: singular reduced mass matrix");
    return lu.solve(rhs);
  }

  // -- the law ---------------------------------------------------------------------------
  // The gait's Bezier coefficients of this chart, its theta range [rad], the gains (law.Gains),
  // the arm's link lengths [m] and the physical joints' torque limits [N m].
  void set_law(const RowMat &leg_alpha, const RowMat &arm_alpha, double theta_plus,
               double theta_minus, py::dict gains, double upper_arm, double forearm,
               const VecRef &torque_limits) {
    if (leg_alpha.rows() != N_LEG || arm_alpha.rows() != N_ARM)
      throw py::value_error("set_law: expected 7 leg and 3 arm outputs");
    if (torque_limits.size() != to_chart_.cols())
      throw py::value_error("set_law: expected a torque limit for each physical joint");
    torque_limits_ = torque_limits;
    leg_ = Cubic(leg_alpha);
    arm_ = Cubic(arm_alpha);
    theta_plus_ = theta_plus;
    theta_minus_ = theta_minus;
    eps_l_ = gains["eps_l"].cast<double>();
    K_l_ = gains["K_l"].cast<double>();
    N_l_ = gains["N_l"].cast<double>();
    M_m_ = gains["M_m"].cast<double>();
    K_m_ = gains["K_m"].cast<double>();
    N_m_ = gains["N_m"].cast<double>();
    eps_m_ = gains["eps_m"].cast<double>();
    l1_ = upper_arm;
    l2_ = forearm;
    law_set_ = true;
  }

  // correction.Correction: beta = (theta_start, theta_mid, a, b, c).
  void set_correction(double theta_start, double theta_mid, const VecRef &a, const VecRef &b,
                      const VecRef &c) {
    check_size("a", a, N_LEG);
    check_size("b", b, N_LEG);
    check_size("c", c, N_LEG);
    theta_start_ = theta_start;
    theta_mid_ = theta_mid;
    a_ = a;
    b_ = b;
    c_ = c;
    quadratic_ = !c.isZero(0.0);
  }

  // HZDController.prepare: every force-free term of the law, in one flat buffer.
  Vec law_prepare(const VecRef &q, const VecRef &dq) {
    if (!law_set_) throw py::value_error("law_prepare: set_law first");
    check_size("q", q, NQ);
    check_size("dq", dq, NQ);
    check_finite("q", q);
    check_finite("dq", dq);
    Vec out(P_SIZE);
    const double th = -q[1] - 0.5 * q[3];
    const double dth = -dq[1] - 0.5 * dq[3];
    const double s = (th - theta_plus_) / (theta_minus_ - theta_plus_);
    const double ds = 1.0 / (theta_minus_ - theta_plus_);

    Vec h_d, h_d_s, h_d_ss, h_m, h_m_s, h_m_ss;
    leg_(s, h_d, h_d_s, h_d_ss);
    arm_(s, h_m, h_m_s, h_m_ss);
    Vec h_c, h_c_1, h_c_2;
    correction(th, h_c, h_c_1, h_c_2);
    const Vec slope_l = h_d_s * ds + h_c_1;
    const Vec curve_l = h_d_ss * ds * ds + h_c_2;
    const Vec slope_m = h_m_s * ds;
    const Vec curve_m = h_m_ss * ds * ds;

    Eigen::Vector3d hand, drift_hand;
    Eigen::Matrix3d jac_hand;
    hand_in_shoulder(q.segment<3>(9), dq.segment<3>(9), hand, jac_hand, drift_hand);

    auto y = out.segment<N_OUT>(P_Y);
    y.head<N_LEG>() = (q.segment<N_LEG>(2) - h_d) - h_c;
    y.tail<N_ARM>() = hand - h_m;
    Eigen::Matrix<double, N_OUT, 1> slopes;
    slopes << slope_l, slope_m;
    Eigen::Matrix<double, N_OUT, NQ> jac = Eigen::Matrix<double, N_OUT, NQ>::Zero();
    for (int i = 0; i < N_LEG; ++i) jac(i, 2 + i) = 1.0;
    jac.block<3, 3>(N_LEG, 9) = jac_hand;
    jac.col(1) -= slopes * -1.0;    // THETA_GRADIENT: d theta / d q2 = -1, d q4 = -1/2
    jac.col(3) -= slopes * -0.5;
    out.segment<N_OUT>(P_DY) = jac * dq;
    auto drift = out.segment<N_OUT>(P_DRIFT);
    drift.head<N_LEG>() = -curve_l * dth * dth;
    drift.tail<N_ARM>() = drift_hand - curve_m * dth * dth;

    q_ = q;
    dq_ = dq;
    // D^-1 from the mass matrix by Cholesky (the reference calls computeMinverse, whose
    // visitors over every joint type would take a minute more to compile here).
    {
      const Eigen::Ref<const Vec> rq(q_);
      pinocchio::crba(model_, data_, rq, pinocchio::Convention::WORLD);
    }
    m_inv_.setIdentity();
    data_.M.selfadjointView<Eigen::Upper>().llt().solveInPlace(m_inv_);
    const Mat &m_inv = m_inv_;
    out.segment<NQ>(P_BIAS) = pinocchio::nonLinearEffects(model_, data_, q_, dq_);
    jac_.setZero();
    pinocchio::computeFrameJacobian(model_, data_, q_, hand_, LWA, jac_);
    // The hand-force map J_E[:3]^T (12, 3), row-major.
    Eigen::Map<RowMat>(out.data() + P_HAND, NQ, 3) = jac_.topRows<3>().transpose();
    // The Jacobian's kinematic pass placed the joints; the torso's orientation is its joint's.
    Eigen::Map<RowMat>(out.data() + P_TORSO, 3, 3) = data_.oMi[torso_].rotation();
    Eigen::Map<RowMat>(out.data() + P_JM, N_OUT, NQ) = jac * m_inv;
    const auto dy = out.segment<N_OUT>(P_DY);
    out.segment<N_LEG>(P_VLEGS) =
        -(N_l_ / eps_l_) * dy.head<N_LEG>() - (K_l_ / (eps_l_ * eps_l_)) * y.head<N_LEG>();
    out.segment<N_ARM>(P_DAMP) = (N_m_ / eps_m_) * dy.tail<N_ARM>();
    out.segment<N_ARM>(P_STIFF) = (K_m_ / (eps_m_ * eps_m_)) * y.tail<N_ARM>();
    out[P_THETA] = th;
    out[P_S] = s;
    return out;
  }

  // HZDController.finish once the hand force is known: the chart input u (10,) [N m], the
  // physical joint torques (NJ,) [N m], how many exceed their limit, and which (1 or 0 each).
  Vec law_finish(const VecRef &p, const VecRef &force) {
    check_size("prepared", p, P_SIZE);
    check_size("force", force, 3);
    check_finite("force", force);
    const Eigen::Vector3d f = force;
    const Eigen::Map<const RowMat> hand(p.data() + P_HAND, NQ, 3);
    const Eigen::Map<const RowMat> torso(p.data() + P_TORSO, 3, 3);
    const Eigen::Map<const RowMat> jm(p.data() + P_JM, N_OUT, NQ);
    const Vec bias = p.segment<NQ>(P_BIAS) - hand * f;
    const Eigen::Vector3d force_torso = torso.transpose() * f;
    Eigen::Matrix<double, N_OUT, 1> v;
    v.head<N_LEG>() = p.segment<N_LEG>(P_VLEGS);
    v.tail<N_ARM>() =
        (force_torso - p.segment<N_ARM>(P_DAMP) - p.segment<N_ARM>(P_STIFF)) / M_m_;
    const Eigen::Matrix<double, N_OUT, 1> rhs = v - p.segment<N_OUT>(P_DRIFT) + jm * bias;
    const Eigen::Matrix<double, N_OUT, N_OUT> decoupling = jm.rightCols<N_OUT>();
    const Vec u = Eigen::PartialPivLU<Eigen::Matrix<double, N_OUT, N_OUT>>(decoupling).solve(rhs);
    if (!u.allFinite()) throw py::value_error("singular matrix");
    const long nj = to_chart_.cols();
    Vec out(N_OUT + 2 * nj + 1);
    out.head<N_OUT>() = u;
    out.segment(N_OUT, nj) = to_chart_.transpose() * u;
    int over = 0;
    for (long j = 0; j < nj; ++j) {
      const bool is_over = std::abs(out[N_OUT + j]) > torque_limits_[j];
      out[N_OUT + nj + 1 + j] = is_over ? 1.0 : 0.0;
      over += is_over;
    }
    out[N_OUT + nj] = over;
    return out;
  }

 private:
  // The leg outputs h_bar = h_d + h_c and their first and second theta-derivatives.
  void leg_outputs(double th, Vec &value, Vec &d1, Vec &d2) const {
    const double s = (th - theta_plus_) / (theta_minus_ - theta_plus_);
    const double ds = 1.0 / (theta_minus_ - theta_plus_);
    leg_(s, value, d1, d2);
    d1 *= ds;
    d2 *= ds * ds;
    Vec h_c, h_c_1, h_c_2;
    correction(th, h_c, h_c_1, h_c_2);
    value += h_c;
    d1 += h_c_1;
    d2 += h_c_2;
  }

  // correction.Correction: h_c and its first and second theta-derivatives at theta.
  void correction(double th, Vec &h_c, Vec &h_c_1, Vec &h_c_2) const {
    h_c = Vec::Zero(N_LEG);
    h_c_1 = Vec::Zero(N_LEG);
    h_c_2 = Vec::Zero(N_LEG);
    const double span = theta_mid_ - theta_start_;
    const double w = th - theta_start_;
    const double sigma = w / span;
    if (!(sigma >= 1.0)) {
      const double g = std::pow(1.0 - sigma, 4);
      const double dg = -4.0 * std::pow(1.0 - sigma, 3) / span;
      const double ddg = 12.0 * std::pow(1.0 - sigma, 2) / (span * span);
      if (!quadratic_) {  // the paper's form, evaluated as it always was
        const Vec line = a_ + b_ * w;
        h_c = line * g;
        h_c_1 = b_ * g + line * dg;
        h_c_2 = 2.0 * b_ * dg + line * ddg;
      } else {
        const Vec line = a_ + (b_ + c_ * w) * w;
        const Vec slope = b_ + 2.0 * c_ * w;
        h_c = line * g;
        h_c_1 = slope * g + line * dg;
        h_c_2 = 2.0 * c_ * g + 2.0 * slope * dg + line * ddg;
      }
    }
  }

  // arm.hand_in_shoulder: the hand [m] in shoulder axes, its Jacobian and drift (dJ/dt) dq_m.
  void hand_in_shoulder(const Eigen::Vector3d &q_m, const Eigen::Vector3d &dq_m,
                        Eigen::Vector3d &hand, Eigen::Matrix3d &jac_hand,
                        Eigen::Vector3d &drift_hand) const {
    const double yaw = q_m[0], pitch = q_m[1], elbow = q_m[2];
    const double c_yaw = std::cos(yaw), s_yaw = std::sin(yaw);
    const double c1 = std::cos(pitch), s1 = std::sin(pitch);
    const double c12 = std::cos(pitch + elbow), s12 = std::sin(pitch + elbow);
    const double reach = l1_ * c1 + l2_ * c12;
    const double height = -(l1_ * s1 + l2_ * s12);
    const double dr0 = -l1_ * s1 - l2_ * s12, dr1 = -l2_ * s12;
    const double dh0 = -l1_ * c1 - l2_ * c12, dh1 = -l2_ * c12;
    hand << reach * c_yaw, reach * s_yaw, height;
    jac_hand << -reach * s_yaw, dr0 * c_yaw, dr1 * c_yaw, reach * c_yaw, dr0 * s_yaw,
        dr1 * s_yaw, 0.0, dh0, dh1;
    const double w_yaw = dq_m[0], w1 = dq_m[1], w2 = dq_m[2], w12 = w1 + w2;
    const double reach_rate = dr0 * w1 + dr1 * w2;
    const double reach_curv = -l1_ * c1 * (w1 * w1) - l2_ * c12 * (w12 * w12);
    const double height_curv = l1_ * s1 * (w1 * w1) + l2_ * s12 * (w12 * w12);
    drift_hand << reach_curv * c_yaw - 2 * reach_rate * s_yaw * w_yaw -
                      reach * c_yaw * (w_yaw * w_yaw),
        reach_curv * s_yaw + 2 * reach_rate * c_yaw * w_yaw - reach * s_yaw * (w_yaw * w_yaw),
        height_curv;
  }

  // Pinocchio's algorithms called with the argument types its library instantiates, so that
  // this file compiles none of them again.
  const Vec &aba(const Vec &q, const Vec &dq, const Vec &tau) {
    const Eigen::Ref<const Vec> rq(q), rdq(dq), rtau(tau);
    return pinocchio::aba(model_, data_, rq, rdq, rtau, pinocchio::Convention::WORLD);
  }

  // B u + J_E^T F at q_: the hand's Jacobian only where there is a force, as the reference does.
  const Vec &forces(const Vec &tau_u, const Eigen::Vector3d &force) {
    if (force[0] != 0.0 || force[1] != 0.0 || force[2] != 0.0) {
      jac_.setZero();
      pinocchio::computeFrameJacobian(model_, data_, q_, hand_, LWA, jac_);
      tau_ = tau_u + jac_.topRows<3>().transpose() * force;
    } else {
      tau_ = tau_u;
    }
    return tau_;
  }

  Model model_, model_ext_;
  Data data_, data_ext_;
  pinocchio::Data::Matrix6x jac_;
  Mat m_inv_ = Mat::Zero(NQ, NQ);
  Vec q_ = Vec::Zero(NQ), dq_ = Vec::Zero(NQ), tau_ = Vec::Zero(NQ);
  pinocchio::FrameIndex hand_, swing_sole_, swing_shin_, base_;
  pinocchio::JointIndex torso_;
  RowMat to_chart_;
  Cubic leg_, arm_;
  Vec torque_limits_;
  bool law_set_ = false;
  double theta_plus_ = 0, theta_minus_ = 0, eps_l_ = 1, K_l_ = 0, N_l_ = 0, M_m_ = 1, K_m_ = 0,
         N_m_ = 0, eps_m_ = 1, l1_ = 0, l2_ = 0;
  double theta_start_ = 0, theta_mid_ = 1;
  Vec a_ = Vec::Zero(N_LEG), b_ = Vec::Zero(N_LEG), c_ = Vec::Zero(N_LEG);
  bool quadratic_ = false;
};

}  // namespace

PYBIND11_MODULE(_chart_kernels, m) {
  m.doc() = "The 1 kHz path of one support chart over Pinocchio's C++ API (see kernels.py).";
  m.attr("PREPARED_SIZE") = P_SIZE;
  m.attr("PREPARED_LAYOUT") = py::dict(
      py::arg("y") = py::make_tuple(P_Y, N_OUT), py::arg("dy") = py::make_tuple(P_DY, N_OUT),
      py::arg("drift") = py::make_tuple(P_DRIFT, N_OUT),
      py::arg("bias") = py::make_tuple(P_BIAS, NQ),
      py::arg("hand_force_map") = py::make_tuple(P_HAND, NQ, 3),
      py::arg("torso") = py::make_tuple(P_TORSO, 3, 3),
      py::arg("jm") = py::make_tuple(P_JM, N_OUT, NQ),
      py::arg("v_legs") = py::make_tuple(P_VLEGS, N_LEG),
      py::arg("arm_damping") = py::make_tuple(P_DAMP, N_ARM),
      py::arg("arm_stiffness") = py::make_tuple(P_STIFF, N_ARM),
      py::arg("theta") = py::make_tuple(P_THETA, 1), py::arg("s") = py::make_tuple(P_S, 1));
  py::class_<ChartKernel>(m, "ChartKernel")
      .def(py::init<const py::dict &, const py::dict &, int, int, int, int, int,
                    const RowMat &>(),
           py::arg("model"), py::arg("model_ext"), py::arg("hand_frame"),
           py::arg("swing_sole_frame"), py::arg("swing_shin_frame"), py::arg("base_frame"),
           py::arg("torso_joint"), py::arg("to_chart"))
      .def("sensors", &ChartKernel::sensors, py::arg("q"), py::arg("dq"), py::arg("p_stance"),
           py::arg("swing_ankle"))
      .def("chart_state", &ChartKernel::chart_state, py::arg("joint_positions"),
           py::arg("joint_velocities"), py::arg("base_position"), py::arg("base_rotation"),
           py::arg("base_linear_velocity"), py::arg("base_angular_velocity"))
      .def("flow", &ChartKernel::flow, py::arg("x"), py::arg("tau_u"), py::arg("force"),
           py::arg("duration"), py::arg("substeps"))
      .def("end_of_tick", &ChartKernel::end_of_tick, py::arg("x"), py::arg("tau_u"),
           py::arg("force"))
      .def("tick", &ChartKernel::tick, py::arg("x"), py::arg("joint_torques"),
           py::arg("force"), py::arg("dt"), py::arg("substeps"))
      .def("swing_height", &ChartKernel::swing_height, py::arg("q"))
      .def("set_law", &ChartKernel::set_law)
      .def("set_correction", &ChartKernel::set_correction)
      .def("law_prepare", &ChartKernel::law_prepare, py::arg("q"), py::arg("dq"))
      .def("law_finish", &ChartKernel::law_finish, py::arg("prepared"), py::arg("force"))
      .def("fhzd_acceleration", &ChartKernel::fhzd_acceleration, py::arg("z"), py::arg("force"));
}
