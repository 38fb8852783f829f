"""Type stubs of wmr's native module (Rust, PyO3). Units are SI: rad, rad/s, m, m/s, N m, N."""

from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

ArrayLike = npt.ArrayLike
Array = npt.NDArray[np.float64]

DEFAULT_SLIP_THRESHOLD: float
"""The odometry's default slip threshold, m/s (docs/model.md §11)."""

class SingularError(ValueError):
    """A state at which the joint-coordinate model is singular or ill-conditioned (J_b)."""

def vehicles() -> List[str]:
    """The names of the bundled vehicles (generated closed-form models compiled in)."""

class Vehicle:
    """A wheeled mobile robot: its model, kinematics and dynamics on NumPy arrays."""

    def __init__(self, vehicle: str, backend: Optional[str] = None) -> None: ...
    @property
    def name(self) -> str: ...
    @property
    def description(self) -> str: ...
    @property
    def source(self) -> str: ...
    @property
    def backend(self) -> str:
        """``"generated"`` or ``"reference"``."""
    @property
    def n(self) -> int:
        """The number of wheel units."""
    @property
    def unit_names(self) -> List[str]: ...
    @property
    def joint_names(self) -> List[str]: ...
    @property
    def motor_names(self) -> List[str]: ...
    @property
    def independent(self) -> Optional[List[str]]: ...
    @property
    def damping(self) -> List[float]: ...
    @property
    def torque_limits(self) -> List[Optional[float]]: ...
    def evaluate(
        self,
        psi: ArrayLike,
        rates: ArrayLike,
        *,
        coordinates: str = "joints",
        g_body: Optional[ArrayLike] = None,
    ) -> Dict[str, Array]:
        """Every matrix of ``wmr eval`` at the states, keyed as its JSON."""
    def dynamics(
        self, psi: ArrayLike, rates: ArrayLike, *, coordinates: str = "joints"
    ) -> Dict[str, Array]:
        """G, Tp, I, C_rates (joints) or Q, I, C_rates (platform)."""
    def inertia_and_c_rates(
        self, psi: ArrayLike, rates: ArrayLike, *, coordinates: str = "joints"
    ) -> Tuple[Array, Array]:
        """The generalized inertia (3, 3) and C times the rates (3), per state."""
    def accelerations(
        self,
        psi: ArrayLike,
        rates: ArrayLike,
        tau: Optional[ArrayLike] = None,
        *,
        coordinates: str = "joints",
        g_body: Optional[ArrayLike] = None,
    ) -> Array:
        """The generalized accelerations under generalized forces tau, damping included; in platform
        coordinates ``rates`` is the twist t_a = (w, v_x, v_y), not the WPILib or ROS order (v_x, v_y, w)."""
    def jacobians(
        self,
        psi: ArrayLike,
        rates: ArrayLike,
        tau: Optional[ArrayLike] = None,
        *,
        coordinates: str = "joints",
        g_body: Optional[ArrayLike] = None,
    ) -> Dict[str, Array]:
        """qdd, dqdd_dpsi, dqdd_drates, dqdd_dtau (docs/model.md §13)."""
    def gravity(self, psi: ArrayLike, *, coordinates: str = "joints") -> Array:
        """Gamma (3, 2): gamma = Gamma g_B on a slope (docs/model.md §19)."""
    def q_matrix(self, psi: ArrayLike) -> Array:
        """Q (2n, 3): q_dot = Q t_a."""
    def joint_rates(self, psi: ArrayLike, twist: ArrayLike) -> Array:
        """All 2n joint rates for a twist t_a, rad/s."""
    def joint_accelerations(
        self, psi: ArrayLike, twist: ArrayLike, twist_dot: ArrayLike
    ) -> Array:
        """All 2n joint accelerations, rad/s^2."""
    def steady_steering(
        self,
        twist: ArrayLike,
        branch: str = "forward",
        *,
        current: Optional[ArrayLike] = None,
    ) -> Array:
        """The steering angles that hold a twist with every steering rate zero, rad."""
    def odometry(
        self,
        dt: Union[float, ArrayLike],
        psi: ArrayLike,
        rates: ArrayLike,
        *,
        slip_threshold: float = 0.02,
        exclusion: bool = True,
        pose: Optional[Sequence[float]] = None,
    ) -> Dict[str, npt.NDArray[Any]]:
        """Slip-robust odometry over N encoder samples: t, twist, twist_cov, pose, residual, slip."""

def simulate(
    vehicle: Vehicle,
    manoeuvre: Optional[str] = None,
    *,
    slope: Optional[float] = None,
    downhill: Optional[float] = None,
    dt: float = 0.1,
    kp: float = 25.0,
    kd: float = 10.0,
    rtol: float = 1e-10,
    atol: float = 1e-11,
    coordinates: str = "auto",
    distribution: str = "minimum-norm",
    open_loop: str = "both",
    parallel: bool = True,
) -> Dict[str, Any]: ...
def plan(
    vehicle: Vehicle,
    manoeuvre: Optional[str] = None,
    *,
    samples: int = 400,
    model: str = "full",
    slope: Optional[float] = None,
    downhill: Optional[float] = None,
) -> Dict[str, Any]: ...
def traction(
    vehicle: Vehicle,
    psi: ArrayLike,
    twist: ArrayLike,
    twist_dot: ArrayLike,
    torques: ArrayLike,
    *,
    slope: float = 0.0,
    downhill: float = 0.0,
    beta: Optional[Union[float, ArrayLike]] = None,
) -> Dict[str, Array]: ...
