"""A campaign's shards on a Dask cluster, merged with the code of ``odocab merge``."""

from __future__ import annotations

import os
import tempfile
from typing import Any


def _shard(index: int, count: int, name: str, kwargs: dict[str, Any]) -> bytes:
    """Runs shard ``index`` of ``count`` on a worker; the shard file's bytes."""
    from . import scenario

    with tempfile.TemporaryDirectory(prefix="odocab-shard-") as work:
        out = os.path.join(work, f"shard-{index}.json")
        scenario(name, shard=(index, count), out=out, **kwargs)
        with open(out, "rb") as f:
            return f.read()


def scenario_on_dask(client: Any, name: str, shards: int, *, json: bool = False,
                     **kwargs: Any) -> Any:
    """``odocab scenario NAME`` split into ``shards`` shards (``--shard I/N``), each a
    task of the Dask ``client`` (``distributed.Client``: a ``LocalCluster`` or a
    scheduler's address), merged here as ``odocab merge`` merges them: the report of
    the single run, the same to the byte with ``json=True``.

    The workers return the shard files' bytes, so they need no shared file system;
    ``kwargs`` are ``scenario``'s (``runs``, ``seed``, ``mismatch``, ``calibration``...),
    and every worker must run the same odocab build (``merge`` checks the version).
    """
    from . import merge

    if shards < 1:
        raise ValueError(f"shards must be at least 1, got {shards}")
    for key in ("shard", "out", "json"):
        if key in kwargs:
            raise ValueError(f"scenario_on_dask sets {key} itself")
    futures = [client.submit(_shard, i, shards, name, kwargs, pure=False)
               for i in range(shards)]
    files = client.gather(futures)
    with tempfile.TemporaryDirectory(prefix="odocab-merge-") as work:
        paths = []
        for i, data in enumerate(files):
            path = os.path.join(work, f"shard-{i}.json")
            with open(path, "wb") as f:
                f.write(data)
            paths.append(path)
        return merge(paths, json=json)
