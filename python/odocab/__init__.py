"""odocab for Python: localization and calibration for car-like vehicles.

The functions are odocab's commands (``simulate``, ``read_run``, ``estimate``,
``calibrate_odometry``, ``scenario``, ``merge``...) and metrics (``ate``, ``rpe``,
``nees``), run by the same Rust code as the ``odocab`` binary. Arrays are numpy;
tables are dicts of arrays (``pandas.DataFrame(run.frames)`` takes one as it is).
Errors raise ``ValueError`` or ``OSError`` with the command's one-line message.
Long calls release the GIL.
"""

from ._odocab import (
    ESTIMATORS,
    Run,
    Vehicle,
    __version__,
    allan,
    ate,
    calibrate_gyro,
    ekf_inputs,
    estimate,
    merge,
    nees,
    read_recording,
    read_run,
    rpe,
    scenario,
    simulate,
)
from .cluster import scenario_on_dask
from .runs import calibrate_odometry

__all__ = [
    "ESTIMATORS",
    "Run",
    "Vehicle",
    "__version__",
    "allan",
    "ate",
    "calibrate_gyro",
    "calibrate_odometry",
    "ekf_inputs",
    "estimate",
    "merge",
    "nees",
    "read_recording",
    "read_run",
    "rpe",
    "scenario",
    "scenario_on_dask",
    "simulate",
]
