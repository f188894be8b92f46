"""RAO sweep and sea states on the one pool: local processes vs dask.distributed."""
import numpy as np
import pytest

from hydroelastic.studies import sea_states, sweeps

SCATTER = "Hs,Tp,heading_deg,duration_s,seed\n3.0,10.0,180,200,1\n2.0,11.0,180,200,2\n"


def test_turning_points():
    y = np.array([0.0, 1.0, 2.0, 2.0, 1.0, -1.0, -1.0, 0.5, 3.0, 2.0])
    assert sea_states.turning_points(y).tolist() == [0, 3, 6, 8, 9]


def test_rao_rows_equal_single_runs_on_the_pool():
    """A sweep point (two worker processes) is the single run of the same wave, bit for bit."""
    from hydroelastic.studies.runs import wave_run
    rows = sweeps.rao_sweep("paper_barge", ["modal"], [0.8, 1.0], processes=2)
    for lol, row in zip((0.8, 1.0), rows):
        r = wave_run("paper_barge", "modal", lol)
        assert row["lambda_over_L"] == lol
        assert row["amplitudes"] == {k: v.tolist() for k, v in r.amplitudes.items()}
        assert row["reference"] == {k: v.tolist() for k, v in r.reference.items()}
        assert (row["omega"], row["step_size"], row["settled"]) == (r.omega, r.step_size,
                                                                  r.settled)


def test_read_scatter_errors(tmp_path):
    f = tmp_path / "bad.csv"
    f.write_text("Hs,Tp\n1,2\n")
    with pytest.raises(ValueError, match="heading_deg"):
        sea_states.read_scatter(f)


def test_sea_states_on_dask_equal_local(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    scatter = tmp_path / "scatter.csv"
    scatter.write_text(SCATTER)
    local = sea_states.sea_states("paper_barge", scatter, processes=1, out_dir=tmp_path / "local")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        # the address, as `--scheduler tcp://...` gives it
        remote = sea_states.sea_states("paper_barge", scatter, scheduler=cluster.scheduler_address,
                                   out_dir=tmp_path / "dask")
    assert len(local) == len(remote) == 2
    for a, b in zip(local, remote):
        for k in ("std_M", "max_M", "min_M", "max_abs_M", "n_samples", "dt"):
            assert a[k] == b[k], k
        assert np.array_equal(a["M"], b["M"]) and np.array_equal(a["time"], b["time"])
        assert a["std_M"] > 0 and a["max_M"] > 0 > a["min_M"]
    assert local[0]["std_M"] > local[1]["std_M"]           # Hs 3 m vs 2 m
    assert (tmp_path / "dask" / "sea_states.csv").read_text() == \
        (tmp_path / "local" / "sea_states.csv").read_text()
    import xarray as xr
    with xr.open_dataset(tmp_path / "local" / "vbm_ss001.nc") as ds:
        assert ds["M_reversals"].size > 10
        assert ds.attrs["std_M"] == local[0]["std_M"]


def test_sweep_parent_blas_thread_and_database_file_caches(tmp_path):
    """The sweep's parent runs OpenBLAS at one thread and restores its count after; a
    database file's attributes and frequency range are cached per version of the file (a
    rewritten file is read again)."""
    import xarray as xr
    from hydroelastic.hydrodynamics.storage import _engine
    from hydroelastic.studies import database_range as dr
    from hydroelastic.studies.pool import _openblas, one_blas_thread
    counts = [get() for _, get in _openblas() if get is not None]
    if counts:
        with one_blas_thread():
            assert [get() for _, get in _openblas() if get is not None] == [1] * len(counts)
        assert [get() for _, get in _openblas() if get is not None] == counts
    path = tmp_path / "db.nc"
    for k, top in enumerate((2.0, 3.0)):
        xr.Dataset(coords={"omega": np.linspace(0.1, top, 5)},
                   attrs={"database_key": f"key{k}"}).to_netcdf(path, engine=_engine())
        version = dr._version(path)
        assert dr._stored_range(*version) == (0.1, top)
        assert dr._stored_attrs(*version)["database_key"] == f"key{k}"
        assert dr._stored_range(*version) is dr._stored_range(*version)     # cached
