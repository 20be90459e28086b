"""Type stubs of the compiled extension (see ``deorbit/__init__.py`` for the package API)."""

from typing import Any, Callable, Dict, List, Optional, Tuple

import numpy as np
import numpy.typing as npt

__version__: str

class Error(Exception):
    """Every error deorbit raises."""

class ScenarioError(Error):
    """A scenario, a design or one of its values is refused (the message names the key)."""

class ModelError(Error):
    """A chaser model cannot be loaded or evaluated."""

class SimulationError(Error):
    """A run failed: it diverged, used up its budget, or its controller raised."""

ArrayLike = npt.ArrayLike
Array = npt.NDArray[np.float64]

def design(
    zeta_f: float = 1.0,
    omega_nf: float = 0.6,
    k_d: float = 100.0,
    k_e: float = 1e4,
    f_d: float = 0.1,
) -> Dict[str, Optional[float]]:
    """The fields of ``deorbit design --json``: m_d, b_d, k_d, zeta_c, omega_nc, v_d, e_ss,
    a_c_min, undershoot, v_max (None when zeta_c >= 1)."""

def design_robust(
    path: str,
    out: Optional[str] = None,
    samples: Optional[int] = None,
) -> Dict[str, Any]:
    """The robust design of the uncertainty set file ``path`` (``docs/robust.md``): searches
    its design variables, certifies the result and the scenario's own design over the set's
    corners and ``samples`` space-filling points (the set's ``certificate.samples`` unless
    given), writes ``robust.json``, ``margins.svg/png`` and ``robust_scenario.toml`` into
    ``out`` when given, and returns the dict ``robust.json`` holds. Raises ``ScenarioError``
    for a set it refuses (by file and key) or one no design meets (naming the requirement)."""

class Scenario:
    """A scenario file and the folder its relative paths resolve against."""

    @staticmethod
    def load(path: str) -> "Scenario": ...
    @staticmethod
    def from_toml(text: str, base_dir: Optional[str] = None) -> "Scenario": ...
    @staticmethod
    def paper_planar() -> "Scenario": ...
    def to_toml(self) -> str: ...
    def set(self, key: str, value: Any) -> None:
        """Set ``key`` ("design.k_d") to ``value`` (None removes it), checked as ``deorbit check``."""
    def get(self, key: str) -> Any: ...
    @property
    def name(self) -> str: ...
    def chaser(self) -> "Chaser": ...

class Trace:
    """A run's trace: ``trace["contact_error"]`` is a column as a numpy array."""

    @property
    def columns(self) -> List[str]: ...
    def __len__(self) -> int: ...
    def __contains__(self, name: str) -> bool: ...
    def __getitem__(self, name: str) -> Array: ...
    def to_pandas(self) -> Any:
        """A pandas DataFrame of every column (needs pandas)."""

class RunResult:
    summary: Dict[str, Any]
    trace: Trace

def simulate(
    scenario: Scenario, trace: bool = True, callback: Optional[Callable[[float], None]] = None
) -> RunResult: ...

class Simulation:
    """A run stepped from Python; ``controller(m)`` (with ``controller.period`` set) is called
    at each control sample with the measurements (a dict of numpy arrays: t, q, u, f_ext,
    f_ext_rate, ee_position, ee_rotation, ee_twist, target_position, target_velocity,
    target_attitude_wxyz, target_angular_velocity) and returns the generalized force
    ``[base wrench; joint torques]`` (nv numbers), held until the next sample."""

    def __init__(
        self, scenario: Scenario, controller: Optional[Callable[[Dict[str, Any]], ArrayLike]] = None
    ) -> None: ...
    def step(self) -> Optional[Dict[str, Any]]: ...
    def run_until(self, t: float) -> float: ...
    @property
    def time(self) -> float: ...
    @property
    def end_time(self) -> float: ...
    @property
    def in_contact(self) -> bool: ...
    @property
    def finished(self) -> bool: ...
    @property
    def steps(self) -> int: ...
    @property
    def state(self) -> Dict[str, Any]:
        """q, u and the target's state; with friction also friction_stretch, friction_stuck,
        slip_distance and friction_work."""
    @property
    def command(self) -> Array: ...
    def summary(self) -> Dict[str, Any]: ...


class Chaser:
    """A chaser model: kinematics and dynamics at given states (numpy arrays in and out)."""

    @staticmethod
    def from_urdf(path: str, root: str = "free", ee: Optional[str] = None) -> "Chaser": ...
    @staticmethod
    def builtin(name: str, root: str = "free", ee: Optional[str] = None) -> "Chaser": ...
    @property
    def nq(self) -> int: ...
    @property
    def nv(self) -> int: ...
    @property
    def joint_names(self) -> List[str]: ...
    @property
    def link_names(self) -> List[str]: ...
    @property
    def total_mass(self) -> float: ...
    def mass_matrix(self, q: ArrayLike) -> Array: ...
    def bias(self, q: ArrayLike, u: ArrayLike) -> Array: ...
    def jacobian(self, q: ArrayLike) -> Array: ...
    def jacobian_dot_times_u(self, q: ArrayLike, u: ArrayLike) -> Array: ...
    def forward_dynamics(
        self,
        q: ArrayLike,
        u: ArrayLike,
        tau: Optional[ArrayLike] = None,
        base_wrench: Optional[ArrayLike] = None,
    ) -> Array: ...
    def ee_pose(self, q: ArrayLike) -> Tuple[Array, Array]: ...
    def momentum(self, q: ArrayLike, u: ArrayLike) -> Dict[str, Any]: ...
