r"""Relative translational models of a leader-follower formation (thesis Section 2.5).

Kernels (plain arrays in, arrays out):

* :func:`two_body_acceleration` / :func:`inertial_acceleration` - (2.35), (2.38)-(2.39), the truth;
* :func:`true_anomaly_model` - (2.52)-(2.56), leader-orbit coordinates from r_l, nu_dot, nu_ddot;
* :func:`leader_orbit_model` - (2.62)-(2.66), Euclidean parameters in the leader orbit frame;
* :func:`follower_body_model` - (2.73)-(2.79), Euclidean parameters in the follower body frame;
* :func:`leader_to_body` / :func:`body_to_leader` - (2.80)-(2.81).

All models are written as the thesis writes them, ``m_f rho_ddot + C rho_dot + D rho + n = F_a + F_d``
with forces in N; each function returns ``rho_ddot``.  The composite forces are
``F = R (f_f - (m_f/m_l) f_l)`` (2.56)/(2.66)/(2.77) - :func:`composite_force`.

:func:`simulate_relative` integrates a chosen model together with the leader orbit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import Enum
from typing import Callable, Optional

import numpy as np

from ..budget import ADAPTIVE_S_PER_STEP, DEFAULT_MAX_STEPS, RELATIVE_ORBIT_RUN, check_run
from ..validate import positive, unit_quaternion, vector
from ..attitude.quaternion import qmul, rotation_matrix
from ..errors import SimulationError, ToolboxInputError
from ..sim.guard import solve_finite
from .constants import MU_EARTH
from .frames import R_eci_orbit_from_state, cross3, orbit_frame_rates_exact, true_anomaly_rates_from_state
from .kepler import OrbitalElements, elements_to_state
from .perturbations import PerturbationModel, Spacecraft

__all__ = [
    "RelativeModel",
    "two_body_acceleration",
    "inertial_acceleration",
    "composite_force",
    "true_anomaly_matrices",
    "true_anomaly_model",
    "euclidean_matrices",
    "leader_orbit_model",
    "follower_body_model",
    "leader_to_body",
    "body_to_leader",
    "relative_from_inertial",
    "inertial_from_relative",
    "LeaderOrbitAligned",
    "ConstantRateAttitude",
    "RelativeOrbitCase",
    "RelativeTrajectory",
    "simulate_relative",
]


class RelativeModel(str, Enum):
    """The relative translational model: true anomaly (2.52), leader orbit (2.62), follower body (2.73)."""

    TRUE_ANOMALY = "true-anomaly"  # (2.52)
    LEADER_ORBIT = "leader-orbit"  # (2.62)
    FOLLOWER_BODY = "follower-body"  # (2.73)
    INERTIAL = "inertial"  # (2.38)-(2.39), difference of two inertial propagations


# --------------------------------------------------------------------------
# kernels
# --------------------------------------------------------------------------
def two_body_acceleration(r_I, mu: float = MU_EARTH) -> np.ndarray:
    """Two-body problem (2.35): ``r_ddot = -mu r / r^3``."""
    r = np.asarray(r_I, dtype=float)
    return -mu * r / (r @ r) ** 1.5


def inertial_acceleration(r_I, f_d_I, f_a_I, m: float, mu: float = MU_EARTH) -> np.ndarray:
    """Perturbed, controlled two-body motion (2.38)/(2.39): ``r_ddot = -mu r/r^3 + f_d/m + f_a/m``."""
    return two_body_acceleration(r_I, mu) + (np.asarray(f_d_I) + np.asarray(f_a_I)) / m


def composite_force(R_X_I, f_follower_I, f_leader_I, m_f: float, m_l: float) -> np.ndarray:
    r"""Composite relative force (2.56), (2.66), (2.77): ``F = R^x_i (f_f - (m_f/m_l) f_l)``."""
    return np.asarray(R_X_I) @ (np.asarray(f_follower_I, dtype=float) - (m_f / m_l) * np.asarray(f_leader_I, dtype=float))


def true_anomaly_matrices(rho_L, r_l: float, nu_dot: float, nu_ddot: float, m_f: float, mu: float = MU_EARTH):
    r"""C_t, D_t and n_t of the true-anomaly model (2.53)-(2.55).

    .. math:: C_t = 2 m_f\dot\nu\begin{bmatrix}0&-1&0\\1&0&0\\0&0&0\end{bmatrix},\
        D_t = m_f\begin{bmatrix}\mu/r_f^3-\dot\nu^2 & -\ddot\nu & 0\\ \ddot\nu & \mu/r_f^3-\dot\nu^2 & 0\\
        0&0&\mu/r_f^3\end{bmatrix},\ n_t = m_f\mu\begin{bmatrix} r_l/r_f^3 - 1/r_l^2\\0\\0\end{bmatrix}

    with ``r_f = |[r_l + x, y, z]|`` (2.42).  Signs re-derived from (2.51): the OCR
    lost them.
    """
    x, y, z = rho_L
    r_f3 = ((r_l + x) ** 2 + y * y + z * z) ** 1.5
    g = mu / r_f3
    C = 2.0 * m_f * nu_dot * np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    D = m_f * np.array([[g - nu_dot**2, -nu_ddot, 0.0], [nu_ddot, g - nu_dot**2, 0.0], [0.0, 0.0, g]])
    n = m_f * mu * np.array([r_l / r_f3 - 1.0 / r_l**2, 0.0, 0.0])
    return C, D, n


def true_anomaly_model(rho_L, rho_dot_L, r_l, nu_dot, nu_ddot, m_f, F_a_L, F_d_L, mu: float = MU_EARTH) -> np.ndarray:
    r"""Relative acceleration of the true-anomaly model (2.52):
    ``m_f rho_ddot + C_t rho_dot + D_t rho + n_t = F_a + F_d``.

    Exact when e_h is constant (2.46), i.e. the leader's perturbations have no
    out-of-plane component (Keplerian leader); the follower may leave the plane.
    """
    C, D, n = true_anomaly_matrices(rho_L, r_l, nu_dot, nu_ddot, m_f, mu)
    return (np.asarray(F_a_L) + np.asarray(F_d_L) - C @ rho_dot_L - D @ rho_L - n) / m_f


def _S(w):
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def euclidean_matrices(rho_X, r_l_X, omega_X, omega_dot_X, m_f: float, mu: float = MU_EARTH):
    r"""C_t, D_t and n_t of (2.63)-(2.65) (frame X = leader orbit) or (2.74)-(2.76) (X = follower body).

    .. math:: C_t = 2 m_f S(\omega),\ D_t = m_f\left[S^2(\omega) + S(\dot\omega) + \frac{\mu}{r_f^3} I\right],\
        n_t = \mu m_f\left(\frac{1}{r_f^3} - \frac{1}{r_l^3}\right) r_l^x

    where ``omega = omega^x_{i,x}`` is the frame's inertial angular velocity in X,
    ``r_l^x = R^x_i r_l`` and ``r_f = |r_l^x + rho|`` (2.18).  (2.65) prints
    ``R^l_i (1/r_f^3 - 1/r_l^3) r_l``, consistent with this.
    """
    rho = np.asarray(rho_X, dtype=float)
    rl = np.asarray(r_l_X, dtype=float)
    rf = rl + rho
    rf3 = (rf @ rf) ** 1.5
    rl3 = (rl @ rl) ** 1.5
    Sw = _S(omega_X)
    C = 2.0 * m_f * Sw
    D = m_f * (Sw @ Sw + _S(omega_dot_X) + (mu / rf3) * np.eye(3))
    n = mu * m_f * (1.0 / rf3 - 1.0 / rl3) * rl
    return C, D, n


def leader_orbit_model(rho_L, rho_dot_L, r_l, omega_IL_L, omega_dot_IL_L, m_f, F_a_L, F_d_L, mu: float = MU_EARTH) -> np.ndarray:
    r"""Relative acceleration in the leader orbit frame (2.62):
    ``m_f rho_ddot + C_t(w) rho_dot + D_t(w_dot, w, r_f) rho + n_t(r_l, r_f) = F_a + F_d``.

    ``r_l`` is the leader radius (r_l^l = [r_l, 0, 0] by (2.17)); ``omega_IL_L`` and
    ``omega_dot_IL_L`` the leader-orbit-frame rates (2.67)-(2.68) in F^l; forces in N, F^l.
    """
    C, D, n = euclidean_matrices(rho_L, np.array([float(r_l), 0.0, 0.0]), omega_IL_L, omega_dot_IL_L, m_f, mu)
    return (np.asarray(F_a_L) + np.asarray(F_d_L) - C @ rho_dot_L - D @ rho_L - n) / m_f


def follower_body_model(rho_B, rho_dot_B, r_l_B, omega_IB_B, omega_dot_IB_B, m_f, F_a_B, F_d_B, mu: float = MU_EARTH) -> np.ndarray:
    r"""Relative acceleration in the follower body frame (2.73)-(2.77).

    ``rho_B = R^fb_i (r_f - r_l)`` (2.69), derivatives taken in F^fb; ``r_l_B = R^fb_i r_l``;
    ``omega_IB_B`` is omega^fb_{i,fb} of (2.79), i.e. ``R^fb_l omega^l_{i,l} + omega^fb_{l,fb}``
    (our reading of the garbled (2.79)).  Forces in N in F^fb, (2.77)/(2.78).
    """
    C, D, n = euclidean_matrices(rho_B, r_l_B, omega_IB_B, omega_dot_IB_B, m_f, mu)
    return (np.asarray(F_a_B) + np.asarray(F_d_B) - C @ rho_dot_B - D @ rho_B - n) / m_f


def leader_to_body(rho_L, rho_dot_L, R_B_L, omega_LB_B):
    r"""(2.80)-(2.81): ``rho^fb = R^fb_l rho_l``, ``rho_dot^fb = -S(omega^fb_{l,fb}) R^fb_l rho_l + R^fb_l rho_dot_l``."""
    R = np.asarray(R_B_L)
    rho_B = R @ rho_L
    return rho_B, -np.cross(omega_LB_B, rho_B) + R @ rho_dot_L


def body_to_leader(rho_B, rho_dot_B, R_B_L, omega_LB_B):
    """Inverse of (2.80)-(2.81) ("for plotting we solve (2.80) for rho_l and differentiate")."""
    R = np.asarray(R_B_L)
    return R.T @ rho_B, R.T @ (np.asarray(rho_dot_B) + np.cross(omega_LB_B, rho_B))


def relative_from_inertial(r_l_I, v_l_I, r_f_I, v_f_I, omega_IL_I=None):
    r"""Truth rotation: ``rho_l = R^l_i (r_f - r_l)`` (2.58) and the rate seen in F^l,
    ``rho_dot_l = R^l_i [(v_f - v_l) - S(omega^i_{i,l})(r_f - r_l)]``.

    ``omega_IL_I`` defaults to (2.67); pass the exact frame rate for a leader with
    out-of-plane perturbations (:func:`orbit_frame_rates_exact`).
    """
    r_l = np.asarray(r_l_I, dtype=float)
    v_l = np.asarray(v_l_I, dtype=float)
    R_I_L = R_eci_orbit_from_state(r_l, v_l)
    w = cross3(r_l, v_l) / (r_l @ r_l) if omega_IL_I is None else np.asarray(omega_IL_I)
    dr = np.asarray(r_f_I) - r_l
    dv = np.asarray(v_f_I) - v_l
    return R_I_L.T @ dr, R_I_L.T @ (dv - cross3(w, dr))


def inertial_from_relative(r_l_I, v_l_I, rho_L, rho_dot_L, omega_IL_I=None):
    """Inverse of :func:`relative_from_inertial`: follower ECI state from (2.18)."""
    r_l = np.asarray(r_l_I, dtype=float)
    v_l = np.asarray(v_l_I, dtype=float)
    R_I_L = R_eci_orbit_from_state(r_l, v_l)
    w = cross3(r_l, v_l) / (r_l @ r_l) if omega_IL_I is None else np.asarray(omega_IL_I)
    dr = R_I_L @ np.asarray(rho_L, dtype=float)
    return r_l + dr, v_l + R_I_L @ np.asarray(rho_dot_L, dtype=float) + cross3(w, dr)


# --------------------------------------------------------------------------
# follower body attitude profiles for the body-frame model
# --------------------------------------------------------------------------
@dataclass(frozen=True)
class LeaderOrbitAligned:
    """Follower body frame fixed relative to the leader orbit frame: ``q_LB`` constant."""

    q_LB: tuple = (1.0, 0.0, 0.0, 0.0)

    def __post_init__(self):
        object.__setattr__(self, "q_LB", tuple(unit_quaternion(self.q_LB, "q_LB")))

    def evaluate(self, t, R_I_L, omega_IL_L, omega_dot_IL_L):
        """Return (R_I_B, omega_IB_B, omega_dot_IB_B)."""
        R_L_B = rotation_matrix(np.array(self.q_LB))
        return R_I_L @ R_L_B, R_L_B.T @ omega_IL_L, R_L_B.T @ omega_dot_IL_L


@dataclass(frozen=True)
class ConstantRateAttitude:
    """Follower body spinning at a constant body rate: ``q_IB(t) = q_IB0 (x) [cos(|w|t/2), w_hat sin(|w|t/2)]``."""

    q_IB0: tuple = (1.0, 0.0, 0.0, 0.0)
    omega_IB_B: tuple = (0.0, 0.0, 0.0)

    def __post_init__(self):
        object.__setattr__(self, "q_IB0", tuple(unit_quaternion(self.q_IB0, "q_IB0")))
        object.__setattr__(self, "omega_IB_B", tuple(vector(self.omega_IB_B, "omega_IB_B", 3)))

    def evaluate(self, t, R_I_L, omega_IL_L, omega_dot_IL_L):
        w = np.array(self.omega_IB_B)
        wn = float(np.linalg.norm(w))
        if wn == 0.0:
            dq = np.array([1.0, 0.0, 0.0, 0.0])
        else:
            dq = np.concatenate(([math.cos(wn * t / 2.0)], (w / wn) * math.sin(wn * t / 2.0)))
        q = qmul(np.array(self.q_IB0), dq)
        return rotation_matrix(q / np.linalg.norm(q)), w, np.zeros(3)


# --------------------------------------------------------------------------
# the simulation entry point
# --------------------------------------------------------------------------
def _spacecraft100():
    return Spacecraft(mass=100.0)


@dataclass(frozen=True)
class RelativeOrbitCase:
    """A validated relative-orbit problem.

    ``leader_orbit``: the leader's elements at t = 0; ``rho0_L`` [m] and ``rho_dot0_L``
    [m/s]: follower relative to the leader in F^l, the rate as seen in the rotating
    F^l; spacecraft and perturbation models for each.  The thesis (Section 2.8.1)
    assumes the leader's perturbations are compensated, hence the empty default.
    """

    leader_orbit: OrbitalElements
    rho0_L: tuple = (0.0, -100.0, 0.0)
    rho_dot0_L: tuple = (0.0, 0.0, 0.0)
    leader: Spacecraft = field(default_factory=_spacecraft100)
    follower: Spacecraft = field(default_factory=_spacecraft100)
    leader_perturbations: PerturbationModel = field(default_factory=PerturbationModel)
    follower_perturbations: PerturbationModel = field(default_factory=PerturbationModel)

    def __post_init__(self):
        if not isinstance(self.leader_orbit, OrbitalElements):
            raise ToolboxInputError("leader_orbit", "must be an OrbitalElements")
        object.__setattr__(self, "rho0_L", tuple(vector(self.rho0_L, "rho0_L", 3)))
        object.__setattr__(self, "rho_dot0_L", tuple(vector(self.rho_dot0_L, "rho_dot0_L", 3)))
        for f, typ in (("leader", Spacecraft), ("follower", Spacecraft),
                       ("leader_perturbations", PerturbationModel), ("follower_perturbations", PerturbationModel)):
            if not isinstance(getattr(self, f), typ):
                raise ToolboxInputError(f, f"must be a {typ.__name__}")


@dataclass(frozen=True)
class RelativeTrajectory:
    """Result of :func:`simulate_relative`.  Arrays are (N, 3) unless noted.

    ``rho_L``/``rho_dot_L``: follower relative to leader in F^l (rate seen in F^l);
    ``r_l_I``/``v_l_I``: leader ECI state; ``J_pos``, ``J_vel`` [m^2 s, m^2/s], ``J_pow``
    [N^2 s]: the running functionals (2.125), shape (N,); ``rho_B``/``rho_dot_B`` for the
    follower-body model, else None.
    """

    model: RelativeModel
    t: np.ndarray
    rho_L: np.ndarray
    rho_dot_L: np.ndarray
    r_l_I: np.ndarray
    v_l_I: np.ndarray
    J_pos: np.ndarray
    J_vel: np.ndarray
    J_pow: np.ndarray
    nfev: int
    rho_B: Optional[np.ndarray] = None
    rho_dot_B: Optional[np.ndarray] = None

    def functionals(self) -> dict:
        return {"J_pos": float(self.J_pos[-1]), "J_vel": float(self.J_vel[-1]), "J_pow": float(self.J_pow[-1])}


def _parse_model(model) -> RelativeModel:
    if isinstance(model, RelativeModel):
        return model
    try:
        return RelativeModel(str(model))
    except ValueError:
        raise ToolboxInputError("model", f"unknown relative model {model!r}; expected one of {[m.value for m in RelativeModel]}") from None


class _Leader:
    """Leader-orbit quantities at one instant (exact frame rates, see orbit_frame_rates_exact)."""

    __slots__ = ("R_I_L", "w_L", "wd_L", "w_I", "a_pert", "a", "r", "v")

    def __init__(self, t, r, v, pert: PerturbationModel, sc: Spacecraft, mu: float, h_fd: float = 0.5):
        a_kep = -mu * r / (r @ r) ** 1.5
        if pert.is_empty:
            a_p = np.zeros(3)
            w_I, wd_I = orbit_frame_rates_exact(r, v, a_kep)
        else:
            a_p = pert.acceleration(t, r, v, sc)
            a = a_kep + a_p
            # total time derivative of a_p along the flow (central difference, O(h^2))
            ap_plus = pert.acceleration(t + h_fd, r + h_fd * v + 0.5 * h_fd**2 * a, v + h_fd * a, sc)
            ap_minus = pert.acceleration(t - h_fd, r - h_fd * v + 0.5 * h_fd**2 * a, v - h_fd * a, sc)
            ap_dot = (ap_plus - ap_minus) / (2.0 * h_fd)
            w_I, wd_I = orbit_frame_rates_exact(r, v, a, a_p, ap_dot)
        self.r, self.v = r, v
        self.a_pert = a_p
        self.a = a_kep + a_p
        self.R_I_L = R_eci_orbit_from_state(r, v)
        self.w_I = w_I
        self.w_L = self.R_I_L.T @ w_I
        self.wd_L = self.R_I_L.T @ wd_I


def simulate_relative(
    case: RelativeOrbitCase,
    duration: float,
    *,
    model=RelativeModel.LEADER_ORBIT,
    control: Optional[Callable] = None,
    reference: Optional[Callable] = None,
    body_attitude=None,
    t_eval=None,
    n_samples: int = 1001,
    rtol: float = 1e-11,
    atol: Optional[np.ndarray] = None,
    method: str = "DOP853",
    max_steps: int = DEFAULT_MAX_STEPS,
) -> RelativeTrajectory:
    r"""Integrate a relative translational model together with the leader orbit.

    Parameters
    ----------
    case : RelativeOrbitCase
        Leader orbit, initial relative state (leader orbit frame), spacecraft and perturbations.
    duration : float
        Simulated time [s] (> 0); e.g. ``4 * case.leader_orbit.period``.
    model : RelativeModel or str
        ``"leader-orbit"`` (2.62), ``"follower-body"`` (2.73), ``"true-anomaly"`` (2.52) or
        ``"inertial"`` (two propagations of (2.38)-(2.39), the truth).
    control : callable ``f(t, rho_L, rho_dot_L) -> F_a_L`` or None
        The composite relative control force F_a of (2.66) **in newtons, in the leader
        orbit frame** (i.e. ``R^l_i (f_af - (m_f/m_l) f_al)``); the relative acceleration
        it produces is ``F_a / m_f``.  In the inertial model it is applied to the follower
        as ``R^i_l F_a`` (leader uncontrolled).
    reference : callable ``t -> (rho_d_L, rho_dot_d_L)`` or None
        Desired relative state for the error functionals; None means the origin.
    body_attitude : LeaderOrbitAligned | ConstantRateAttitude | None
        Follower body attitude for the body-frame model (default: aligned with F^l).
    max_steps : int
        A run estimated at more than ``max_steps`` adaptive steps (one per
        :data:`toolbox.budget.ADAPTIVE_S_PER_STEP` = 10 s, as a relative-orbit scenario file)
        is refused before it starts (:func:`toolbox.budget.check_run`).

    Notes
    -----
    The leader moves by (2.38) with its perturbations; its orbit-frame rates are the
    exact rates of the frame (2.17) (:func:`orbit_frame_rates_exact`; equal to
    (2.67)-(2.68) without out-of-plane leader perturbation).  The functionals (2.125)
    ``J_pos = int |rho - rho_d|^2``, ``J_vel = int |rho_dot - rho_dot_d|^2``,
    ``J_pow = int F_a^T F_a`` are integrated as three extra states.  Raises
    :class:`SimulationError` if the integrator fails.
    """
    if not isinstance(case, RelativeOrbitCase):
        raise ToolboxInputError("case", "must be a RelativeOrbitCase")
    T = positive(duration, "duration")
    check_run(T, ADAPTIVE_S_PER_STEP, max_steps, what=RELATIVE_ORBIT_RUN, t_name="duration",
              hint="reduce duration or raise max_steps")
    model = _parse_model(model)
    if control is not None and not callable(control):
        raise ToolboxInputError("control", "must be callable f(t, rho_L, rho_dot_L) -> force [N] in F^l")
    if reference is not None and not callable(reference):
        raise ToolboxInputError("reference", "must be callable t -> (rho_d_L, rho_dot_d_L)")
    if body_attitude is None:
        body_attitude = LeaderOrbitAligned()
    if not callable(getattr(body_attitude, "evaluate", None)):
        raise ToolboxInputError("body_attitude", "must provide evaluate(t, R_I_L, omega_IL_L, omega_dot_IL_L)")
    mu = case.leader_orbit.mu
    m_f, m_l = case.follower.mass, case.leader.mass
    pl, pf = case.leader_perturbations, case.follower_perturbations
    scl, scf = case.leader, case.follower

    def forces(t, rho_L, rho_dot_L):
        F = np.zeros(3) if control is None else vector(control(t, rho_L, rho_dot_L), "control(t, rho, rho_dot)", 3)
        if reference is None:
            e_p, e_v = rho_L, rho_dot_L
        else:
            rd, rdd = reference(t)
            e_p, e_v = rho_L - np.asarray(rd, dtype=float), rho_dot_L - np.asarray(rdd, dtype=float)
        return F, np.array([e_p @ e_p, e_v @ e_v, F @ F])

    def follower_state(L: _Leader, rho_L, rho_dot_L):
        return inertial_from_relative(L.r, L.v, rho_L, rho_dot_L, L.w_I)

    def rhs(t, x):
        r_l, v_l = x[0:3], x[3:6]
        L = _Leader(t, r_l, v_l, pl, scl, mu)
        dx = np.empty(15)
        dx[0:3] = v_l
        dx[3:6] = L.a
        if model is RelativeModel.INERTIAL:
            r_f, v_f = x[6:9], x[9:12]
            rho_L, rho_dot_L = relative_from_inertial(r_l, v_l, r_f, v_f, L.w_I)
            F_a_L, dJ = forces(t, rho_L, rho_dot_L)
            a_f = two_body_acceleration(r_f, mu) + pf.acceleration(t, r_f, v_f, scf) + L.R_I_L @ F_a_L / m_f
            dx[6:9] = v_f
            dx[9:12] = a_f
        elif model is RelativeModel.FOLLOWER_BODY:
            rho_B, rho_dot_B = x[6:9], x[9:12]
            R_I_B, w_B, wd_B = body_attitude.evaluate(t, L.R_I_L, L.w_L, L.wd_L)
            R_B_L = R_I_B.T @ L.R_I_L
            w_LB_B = w_B - R_B_L @ L.w_L
            rho_L, rho_dot_L = body_to_leader(rho_B, rho_dot_B, R_B_L, w_LB_B)
            F_a_L, dJ = forces(t, rho_L, rho_dot_L)
            r_f, v_f = follower_state(L, rho_L, rho_dot_L)
            F_d_B = composite_force(R_I_B.T, pf.acceleration(t, r_f, v_f, scf) * m_f, L.a_pert * m_l, m_f, m_l)
            dx[6:9] = rho_dot_B
            dx[9:12] = follower_body_model(rho_B, rho_dot_B, R_I_B.T @ r_l, w_B, wd_B, m_f, R_B_L @ F_a_L, F_d_B, mu)
        else:
            rho_L, rho_dot_L = x[6:9], x[9:12]
            F_a_L, dJ = forces(t, rho_L, rho_dot_L)
            r_f, v_f = follower_state(L, rho_L, rho_dot_L)
            F_d_L = composite_force(L.R_I_L.T, pf.acceleration(t, r_f, v_f, scf) * m_f, L.a_pert * m_l, m_f, m_l)
            if model is RelativeModel.LEADER_ORBIT:
                acc = leader_orbit_model(rho_L, rho_dot_L, math.sqrt(r_l @ r_l), L.w_L, L.wd_L, m_f, F_a_L, F_d_L, mu)
            else:
                rl, nu_dot, nu_ddot = true_anomaly_rates_from_state(r_l, v_l, L.a)
                acc = true_anomaly_model(rho_L, rho_dot_L, rl, nu_dot, nu_ddot, m_f, F_a_L, F_d_L, mu)
            dx[6:9] = rho_dot_L
            dx[9:12] = acc
        dx[12:15] = dJ
        return dx

    # initial state
    r0, v0 = elements_to_state(case.leader_orbit)
    L0 = _Leader(0.0, r0, v0, pl, scl, mu)
    rho0, rhod0 = np.array(case.rho0_L), np.array(case.rho_dot0_L)
    x0 = np.zeros(15)
    x0[0:3], x0[3:6] = r0, v0
    if model is RelativeModel.INERTIAL:
        x0[6:9], x0[9:12] = inertial_from_relative(r0, v0, rho0, rhod0, L0.w_I)
    elif model is RelativeModel.FOLLOWER_BODY:
        R_I_B, w_B, _ = body_attitude.evaluate(0.0, L0.R_I_L, L0.w_L, L0.wd_L)
        R_B_L = R_I_B.T @ L0.R_I_L
        x0[6:9], x0[9:12] = leader_to_body(rho0, rhod0, R_B_L, w_B - R_B_L @ L0.w_L)
    else:
        x0[6:9], x0[9:12] = rho0, rhod0

    if atol is None:
        rscale = case.leader_orbit.a
        vscale = math.sqrt(mu / rscale)
        rel = max(1.0, float(np.linalg.norm(rho0)))
        if model is RelativeModel.INERTIAL:
            atol = np.r_[[1e-14 * rscale] * 3, [1e-14 * vscale] * 3, [1e-14 * rscale] * 3, [1e-14 * vscale] * 3, [1e-6] * 3]
        else:
            atol = np.r_[[1e-14 * rscale] * 3, [1e-14 * vscale] * 3, [1e-12 * rel] * 3, [1e-15 * rel] * 3, [1e-6] * 3]
    if t_eval is None:
        t_eval = np.linspace(0.0, T, int(n_samples))
    else:
        t_eval = np.asarray(t_eval, dtype=float)
    sol = solve_finite("relative-orbit run", rhs, (0.0, T), x0, method=method, t_eval=t_eval, rtol=rtol, atol=atol)
    if not sol.success:
        raise SimulationError(f"relative-orbit run ({model.value}): the integrator failed: {sol.message}")

    X = sol.y.T
    N = X.shape[0]
    rho_L = np.empty((N, 3))
    rho_dot_L = np.empty((N, 3))
    rho_B = rho_dot_B = None
    if model is RelativeModel.INERTIAL or model is RelativeModel.FOLLOWER_BODY:
        if model is RelativeModel.FOLLOWER_BODY:
            rho_B, rho_dot_B = X[:, 6:9].copy(), X[:, 9:12].copy()
        for k in range(N):
            L = _Leader(sol.t[k], X[k, 0:3], X[k, 3:6], pl, scl, mu)
            if model is RelativeModel.INERTIAL:
                rho_L[k], rho_dot_L[k] = relative_from_inertial(X[k, 0:3], X[k, 3:6], X[k, 6:9], X[k, 9:12], L.w_I)
            else:
                R_I_B, w_B, _ = body_attitude.evaluate(sol.t[k], L.R_I_L, L.w_L, L.wd_L)
                R_B_L = R_I_B.T @ L.R_I_L
                rho_L[k], rho_dot_L[k] = body_to_leader(X[k, 6:9], X[k, 9:12], R_B_L, w_B - R_B_L @ L.w_L)
    else:
        rho_L[:], rho_dot_L[:] = X[:, 6:9], X[:, 9:12]
    return RelativeTrajectory(
        model=model,
        t=sol.t,
        rho_L=rho_L,
        rho_dot_L=rho_dot_L,
        r_l_I=X[:, 0:3].copy(),
        v_l_I=X[:, 3:6].copy(),
        J_pos=X[:, 12].copy(),
        J_vel=X[:, 13].copy(),
        J_pow=X[:, 14].copy(),
        nfev=int(sol.nfev),
        rho_B=rho_B,
        rho_dot_B=rho_dot_B,
    )
