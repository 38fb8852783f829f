"""wmr: kinematics and dynamics of wheeled mobile robots whose wheels are all steered and driven.

The vehicle models of the ``wmr`` Rust library on NumPy arrays: the bundled vehicles'
generated closed-form models or the numeric reference of any vehicle file, the forward dynamics
and its Jacobians in joint or platform coordinates, gravity on a slope, the controller
kinematics and slip-robust odometry, the simulator, the time-optimal planner and the
traction analysis. Units are SI throughout (rad, rad/s, m, m/s, N m, N, kg); the symbols and
equations are those of docs/model.md in the repository. In platform coordinates the rates
are the twist t_a = (w, v_x, v_y), the turning rate first; WPILib and ROS order the same
three as (v_x, v_y, w).

>>> import numpy as np, wmr
>>> v = wmr.Vehicle("paper")
>>> psi = np.zeros((1000, v.n)); rates = np.ones((1000, 3))
>>> I, c = v.inertia_and_c_rates(psi, rates)      # (1000, 3, 3), (1000, 3)
>>> qdd = v.accelerations(psi, rates, tau=[0.0, 0.0, 1.0])  # theta_ddot_a, (1000, 3)

Batches run in Rust on every core with the GIL released. Bad input raises ValueError; a
singular state raises SingularError, a subclass of ValueError.
"""

from typing import Any, Dict, Optional, Union

from ._wmr import (
    DEFAULT_SLIP_THRESHOLD,
    SingularError,
    Vehicle,
    vehicles,
)
from . import _wmr

__all__ = [
    "DEFAULT_SLIP_THRESHOLD",
    "SingularError",
    "Vehicle",
    "plan",
    "simulate",
    "traction",
    "vehicles",
]


def _vehicle(vehicle: Union[Vehicle, str]) -> Vehicle:
    return vehicle if isinstance(vehicle, Vehicle) else Vehicle(vehicle)


def simulate(vehicle: Union[Vehicle, str], manoeuvre: Optional[str] = None, **options: Any) -> Dict[str, Any]:
    return _wmr.simulate(_vehicle(vehicle), manoeuvre, **options)


def plan(vehicle: Union[Vehicle, str], manoeuvre: Optional[str] = None, **options: Any) -> Dict[str, Any]:
    return _wmr.plan(_vehicle(vehicle), manoeuvre, **options)


def traction(vehicle: Union[Vehicle, str], psi: Any, twist: Any, twist_dot: Any, torques: Any, **options: Any) -> Dict[str, Any]:
    return _wmr.traction(_vehicle(vehicle), psi, twist, twist_dot, torques, **options)


simulate.__doc__ = (_wmr.simulate.__doc__ or "") + "\n\nvehicle may also be a bundled name or a file path."
plan.__doc__ = (_wmr.plan.__doc__ or "") + "\n\nvehicle may also be a bundled name or a file path."
traction.__doc__ = (_wmr.traction.__doc__ or "") + "\n\nvehicle may also be a bundled name or a file path."
