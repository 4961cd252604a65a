"""Type stubs of odocab (the Rust extension ``odocab._odocab`` and ``odocab.cluster``)."""

from os import PathLike
from typing import Any, Literal, Optional, Sequence, Tuple, Union, overload

import numpy as np
import numpy.typing as npt

_Path = Union[str, PathLike[str]]
_F64 = npt.NDArray[np.float64]
_Estimator = Literal["odometry", "seed-ekf", "model-ekf", "ekf", "ekf-oracle", "ekf-smoother"]

__version__: str
#: Every estimator name ``estimate`` knows.
ESTIMATORS: list[str]

class Vehicle:
    """A vehicle's geometry: a shipped one (``cycab``, ``car``, ``tricycle``) or a TOML file."""

    @staticmethod
    def load(config: str) -> Vehicle:
        """Reads the vehicle as ``--config`` does. ValueError/OSError when it cannot."""
    @property
    def name(self) -> str: ...
    @property
    def wheelbase_m(self) -> float: ...
    @property
    def max_steer_rad(self) -> float: ...
    def kinematics(
        self, speed: float, steer: float, wheel_law: Literal["separate", "uniform"] = "separate"
    ) -> dict[str, Any]:
        """``odocab kinematics --json``: each wheel's angle and speed, the yaw rate."""

class Run:
    """A run's frames and truth, simulated or read; what ``estimate`` takes."""

    @property
    def source(self) -> str: ...
    @property
    def vehicle(self) -> str:
        """The vehicle's name."""
    @property
    def frames(self) -> dict[str, _F64]:
        """One array per column: ``time_s``, ``encoder_WHEEL`` (raw counts, NaN without a
        reading), ``steer_rad``, ``gyro_v``, ``compass_rad``, ``battery_v``, ``fix_x_m``,
        ``fix_y_m`` (NaN between samples)."""
    @property
    def truth(self) -> dict[str, _F64]:
        """R's truth: ``time_s``, ``x_m``, ``y_m``, ``theta_rad`` (NaN for positions
        only), ``path_length_m``; empty arrays without a truth."""
    def write_csv(self, path: _Path) -> None:
        """Writes a native CSV run and its truth beside it (``NAME.truth.csv``)."""
    def __len__(self) -> int: ...

def simulate(
    scenario: str,
    seed: int = 0,
    config: Optional[str] = None,
    sim_config: Optional[str] = None,
    wheel_law: Literal["separate", "uniform"] = "separate",
    tracker_offset: Tuple[float, float] = (0.0, 0.0),
    tracker_hz: Optional[float] = None,
    tracker_sigma: float = 0.0,
    truth_heading: bool = True,
) -> Run:
    """Drives ``scenario`` on the simulated vehicle as ``odocab bench-data run`` does;
    the truth is R's exact pose at every frame unless the tracker's settings say otherwise."""

def read_run(
    path: _Path,
    mapping: Optional[_Path] = None,
    config: Optional[str] = None,
    tracker: Optional[Tuple[float, float]] = None,
) -> Run:
    """Reads a CSV run (native, its truth beside it; or foreign through a TOML mapping)."""

def read_recording(path: _Path, salvage: bool = False) -> Run:
    """Reads an MCAP recording of ``odocab sim --record``."""

def estimate(
    run: Run, estimator: _Estimator = "ekf", calibration: Optional[str] = None
) -> dict[str, Any]:
    """The estimator's estimate of every frame, as ``odocab replay`` runs it:
    ``time_s`` (n,), ``pose`` (n, 3: x, y, θ), ``covariance`` (n, 3, 3) or None."""

def ekf_inputs(run: Run, calibration: Optional[str] = None) -> dict[str, Any]:
    """What ``ekf``'s front end hands its filter for every frame, with the setup
    ``estimate(run, "ekf", calibration)`` uses, and the filter's constants: the input of
    a reimplementation of its filter model (``scripts/filterpy_ekf.py``). Arrays
    ``time_s``, ``dt_s``, ``has_odometry``, ``ds_m``, ``dtheta_rad``, ``yaw_from_wheels``,
    ``beta_rad``, ``curvature_per_m``, ``rate_rad_s`` and ``compass_rad`` (NaN: none),
    ``quiet_frames``, ``quantum_counts``, ``has_fix``, ``trig`` (n, wheels, 2: each wheel's
    sin δ, cos δ); ``constants``, a dict of floats."""

def calibrate_odometry(
    runs: Sequence[Union[_Path, Run]],
    config: Optional[str] = None,
    hold_out: Sequence[Union[_Path, Run]] = (),
    mapping: Optional[_Path] = None,
    tracker: Optional[Tuple[float, float]] = None,
    window: Optional[float] = None,
    loss: Literal["huber", "cauchy", "none"] = "huber",
    fit_time_offset: bool = False,
    plot: Optional[_Path] = None,
    write_calibration: Optional[_Path] = None,
) -> dict[str, Any]:
    """``odocab calibrate odometry --json`` on CSV runs with their truth, or on ``Run``
    objects of the vehicle ``config`` loads (written as native CSV runs first, without
    a ``mapping``)."""

def calibrate_gyro(
    runs: Sequence[str],
    counts_per_rev: Optional[int] = None,
    plot: Optional[_Path] = None,
    write_calibration: Optional[_Path] = None,
) -> dict[str, Any]:
    """``odocab calibrate gyro --json`` on rate-table runs (``FILE`` or ``FILE@ANGLE``)."""

def allan(
    path: _Path,
    calibration: Optional[_Path] = None,
    scale_v_per_dps: Optional[float] = None,
    plot: Optional[_Path] = None,
    write_calibration: Optional[_Path] = None,
) -> dict[str, Any]:
    """``odocab allan --json``: the gyro's noise from a static recording."""

@overload
def scenario(
    name: str, runs: int = 1, seed: int = 0, mismatch: Optional[str] = None,
    config: Optional[str] = None, sim_config: Optional[str] = None,
    wheel_law: Literal["separate", "uniform"] = "separate", calibration: str = "drive",
    surveyed_start: bool = False, record: Optional[_Path] = None,
    shard: Optional[Tuple[int, int]] = None, out: Optional[_Path] = None,
    json: Literal[False] = False,
) -> dict[str, Any]: ...
@overload
def scenario(
    name: str, runs: int = 1, seed: int = 0, mismatch: Optional[str] = None,
    config: Optional[str] = None, sim_config: Optional[str] = None,
    wheel_law: Literal["separate", "uniform"] = "separate", calibration: str = "drive",
    surveyed_start: bool = False, record: Optional[_Path] = None,
    shard: Optional[Tuple[int, int]] = None, out: Optional[_Path] = None,
    *, json: Literal[True],
) -> str:
    """``odocab scenario``: the report (with ``json=True`` the text ``--json`` prints);
    with ``shard=(I, N)`` and ``out``, shard I of N written to ``out`` for ``merge``."""

@overload
def merge(files: Sequence[_Path], json: Literal[False] = False) -> dict[str, Any]: ...
@overload
def merge(files: Sequence[_Path], json: Literal[True]) -> str:
    """``odocab merge``: the campaign's report from all its shard files."""

def ate(truth: npt.ArrayLike, estimate: npt.ArrayLike, align: bool = True) -> float:
    """RMS position error, m, of (n, 3) or (n, 2) arrays sampled at the same instants,
    after the rigid alignment minimizing it (evo's APE with ``--align``) when ``align``."""

def rpe(truth: npt.ArrayLike, estimate: npt.ArrayLike) -> dict[str, float]:
    """RMS relative pose error over each 5 m of true path: ``rpe_pct``, ``rpe_deg``."""

def nees(truth: npt.ArrayLike, estimate: npt.ArrayLike, covariance: npt.ArrayLike) -> _F64:
    """Each sample's NEES of (x, y, θ); NaN where the covariance is not positive definite."""

def scenario_on_dask(client: Any, name: str, shards: int, *, json: bool = False,
                     **kwargs: Any) -> Any:
    """``scenario`` split into ``shards`` tasks of a Dask client, merged as ``merge`` does."""
