"""``calibrate_odometry`` on runs in memory (``simulate``, ``read_run``) as on files."""

from __future__ import annotations

import os
import tempfile
from typing import Any, Sequence

from . import _odocab


def calibrate_odometry(runs: Sequence[Any], config: Any = None, hold_out: Sequence[Any] = (),
                       mapping: Any = None, **kwargs: Any) -> Any:
    """``odocab calibrate odometry --json``: the odometry fitted on ``runs``, checked on
    ``hold_out``. Each is a CSV run with its truth beside it (read through ``mapping``
    when one is given), or a ``Run``, written first as a native CSV run (``Run.write_csv``)
    to a temporary folder (the report names it by its ``source``). A ``Run`` must be of
    the vehicle ``config`` loads; it is read already, so no ``mapping`` goes with it, and
    a mapping's tracker point or clock offset is given as ``tracker=`` or
    ``fit_time_offset=True``.
    """
    given = [r for r in (*runs, *hold_out) if isinstance(r, _odocab.Run)]
    if not given:
        return _odocab.calibrate_odometry(runs, config=config, hold_out=hold_out,
                                          mapping=mapping, **kwargs)
    if mapping is not None:
        raise ValueError("mapping: it reads files, and a Run is read already: "
                         "give Runs without a mapping, or files with it")
    vehicle = _odocab.Vehicle.load(config if config is not None else "cycab").name
    for r in given:
        if r.vehicle != vehicle:
            raise ValueError(f"a run of the vehicle {r.vehicle!r} fitted as {vehicle!r}: "
                             "give the run's vehicle as config=")
    sources: dict[str, str] = {}
    with tempfile.TemporaryDirectory(prefix="odocab-calibrate-") as work:

        def files(items: Sequence[Any], label: str) -> list[Any]:
            out = []
            for i, r in enumerate(items):
                if isinstance(r, _odocab.Run):
                    path = os.path.join(work, f"{label}-{i}.csv")
                    r.write_csv(path)
                    sources[path] = r.source
                    r = path
                out.append(r)
            return out

        report = _odocab.calibrate_odometry(files(runs, "run"), config=config,
                                            hold_out=files(hold_out, "hold-out"), **kwargs)
    return _renamed(report, sources)


def _renamed(value: Any, names: dict[str, str]) -> Any:
    """``value`` with every string that is a key of ``names`` replaced by its name."""
    if isinstance(value, str):
        return names.get(value, value)
    if isinstance(value, dict):
        return {k: _renamed(v, names) for k, v in value.items()}
    if isinstance(value, list):
        return [_renamed(v, names) for v in value]
    return value
