"""Chapter 2 orbital models: Kepler orbits, frames, perturbations and relative translation.

Submodules: :mod:`.constants`, :mod:`.kepler` (Section 2.2), :mod:`.frames` (2.3-2.4,
(2.67)-(2.68)), :mod:`.perturbations` (2.7.1), :mod:`.ephemeris` (Sun/Moon for (2.119)),
:mod:`.torques` (2.7.2) and :mod:`.relative` (2.5, with :func:`simulate_relative`).
"""

from .constants import J2, J3, MU_EARTH, OMEGA_EARTH, R_EARTH
from .ephemeris import julian_date, moon_position_eci, sun_position_eci
from .frames import (
    R_ecef_ned,
    R_eci_ecef,
    R_eci_orbit,
    R_eci_orbit_from_state,
    R_orbit_aux,
    R_orbit_aux_from_state,
    R_orbit_eci,
    orbit_frame_rates,
    orbit_frame_rates_exact,
    true_anomaly_rates_from_state,
)
from .kepler import (
    OrbitalElements,
    eccentric_from_true_anomaly,
    elements_from_altitudes,
    elements_to_state,
    kepler_residual,
    mean_from_true_anomaly,
    orbit_rate,
    orbit_rate_dot,
    propagate_kepler,
    solve_kepler,
    state_to_elements,
    true_anomaly_from_eccentric,
    true_from_mean_anomaly,
)
from .perturbations import (
    ExponentialAtmosphere,
    Perturbation,
    PerturbationModel,
    PiecewiseExponentialAtmosphere,
    Spacecraft,
    drag_acceleration,
    j2_acceleration,
    j3_acceleration,
    parse_perturbations,
    semi_major_axis_decay_rate,
    srp_acceleration,
    third_body_acceleration,
)
from .relative import (
    ConstantRateAttitude,
    LeaderOrbitAligned,
    RelativeModel,
    RelativeOrbitCase,
    RelativeTrajectory,
    body_to_leader,
    composite_force,
    follower_body_model,
    leader_orbit_model,
    leader_to_body,
    relative_from_inertial,
    inertial_from_relative,
    simulate_relative,
    true_anomaly_model,
    two_body_acceleration,
)
from .torques import (
    DEFAULT_CM_OFFSET_B,
    disturbance_torque_B,
    gravity_gradient_torque,
    offset_torque,
    total_disturbance_torque,
)

__all__ = [name for name in dir() if not name.startswith("_")]
