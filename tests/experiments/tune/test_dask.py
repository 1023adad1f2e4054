"""With --dask the driver keeps the study and the cluster runs the worlds: the same
study as in one process."""

from __future__ import annotations

import pytest

from apfnav.experiments.tune.run import tune

from conftest import trial_rows  # isort: skip


def test_a_dask_cluster_runs_the_worlds_of_the_same_study(tiny, tmp_path, fast_tpe):
    distributed = pytest.importorskip("distributed")
    suite, space = tiny
    kw = dict(trials=3, space=space, chunks=2, evaluate_held_out=False)
    tune(str(suite), study=tmp_path / "inline.sqlite", workers=0, **kw)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=None) as cluster:
        res = tune(str(suite), study=tmp_path / "dask.sqlite", dask=cluster.scheduler_address,
                   **kw)
    assert res.summary.runs == 3 * 3  # three trials of the three training worlds
    assert trial_rows(tmp_path / "dask.sqlite") == trial_rows(tmp_path / "inline.sqlite")
