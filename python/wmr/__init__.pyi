"""Type stubs of the wmr package; the native classes and functions are in _wmr.pyi."""

from typing import Any, Dict, Optional, Union

from numpy.typing import ArrayLike

from ._wmr import DEFAULT_SLIP_THRESHOLD as DEFAULT_SLIP_THRESHOLD
from ._wmr import SingularError as SingularError
from ._wmr import Vehicle as Vehicle
from ._wmr import vehicles as vehicles

def simulate(
    vehicle: Union[Vehicle, str], manoeuvre: Optional[str] = None, **options: Any
) -> Dict[str, Any]:
    """Runs a manoeuvre as ``wmr simulate``: the CSV columns as arrays, "summary", "failure"."""

def plan(
    vehicle: Union[Vehicle, str], manoeuvre: Optional[str] = None, **options: Any
) -> Dict[str, Any]:
    """The fastest timing of a path as ``wmr plan``: the CSV columns, "summary", "planned"."""

def traction(
    vehicle: Union[Vehicle, str],
    psi: ArrayLike,
    twist: ArrayLike,
    twist_dot: ArrayLike,
    torques: ArrayLike,
    **options: Any,
) -> Dict[str, Any]:
    """Contact forces, normal loads and utilisation: f_long_i, f_lat_i, normal_i, util_i."""
