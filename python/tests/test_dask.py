"""A campaign's shards on a Dask LocalCluster of separate worker processes, merged with
`odocab merge`'s code: the same report as the single run, byte for byte."""

import os

import pytest

import odocab

import distributed  # noqa: E402


def test_shards_on_dask_workers_merge_to_the_single_run():
    # Tiny: 3 runs of the shortest scenario, the lab's calibration skipped.
    campaign = dict(runs=3, seed=11, calibration="nominal")
    single = odocab.scenario("umbmark-cw", json=True, **campaign)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        merged = odocab.scenario_on_dask(client, "umbmark-cw", shards=3, json=True,
                                         **campaign)
        pids = set(client.run(lambda: os.getpid()).values())
    assert len(pids) == 2 and os.getpid() not in pids
    assert merged == single


def test_a_shard_count_below_one_is_refused():
    with pytest.raises(ValueError, match="shards"):
        odocab.scenario_on_dask(None, "umbmark-cw", shards=0)
