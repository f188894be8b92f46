"""Faults, resumes and shared folders (issue 22, sections 1-2): a resume never mixes two
runs, a broken journal loses no point, one ``--out`` takes one run at a time, names
from data are safe file stems.  Each case drives the real command line (in-process
through ``hydroelastic.cli.main``; a subprocess for two concurrent runs and for kills),
on paper_barge with short records, and asserts the exit status, one line without a
traceback or "internal error", what is kept on disk and, for a resume, that the result
equals an uninterrupted run's."""
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import xarray as xr

from hydroelastic.cli import main
from hydroelastic.cli.outlock import LOCK_NAME

#: two short records (the statistics window of 120 s records is short: fine for the
#: equality tests); TWO_LONG, long enough for the Weibull fits of a long term
SCATTER = "Hs,Tp,heading_deg,duration_s,name\n3.0,10.0,180,120,a\n2.0,11.0,180,120,b\n"
TWO_LONG = ("Hs,Tp,heading_deg,duration_s,name,occurrences\n3.0,10.0,180,400,a,2\n"
            "2.0,11.0,180,400,b,1\n")
SEA = ["sea-states", "--processes", "1", "--no-figures"]
RAO = ["rao", "--structure", "modal", "--lambda-over-L", "1.0,1.5", "--processes", "1"]


def _main(argv, capsys):
    try:
        code = main([str(a) for a in argv])
    except SystemExit as exc:
        code = exc.code
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err and "internal error" not in out + err, err[-2000:]
    return code, out, err


def _ok(argv, capsys):
    code, out, err = _main(argv, capsys)
    assert code == 0, err[-2000:]
    return out, err


def _refused(argv, capsys, *needles, status=2):
    code, out, err = _main(argv, capsys)
    assert code == status, (code, err[-2000:])
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    for n in needles:
        assert n in lines[0], (n, lines[0])
    return lines[0]


def _text(folder, *names):
    return {n: (Path(folder) / n).read_text() for n in names}


def _lines(path):
    p = Path(path)
    return p.read_text(errors="replace").splitlines() if p.exists() else []


@pytest.fixture(scope="module")
def scatter(tmp_path_factory):
    d = tmp_path_factory.mktemp("scatter")
    (d / "sc.csv").write_text(SCATTER)
    (d / "long.csv").write_text(TWO_LONG)
    return d


@pytest.fixture(scope="module")
def sea_whole(scatter, tmp_path_factory):
    """An uninterrupted sea-states run (with the design values) at the default step."""
    out = tmp_path_factory.mktemp("sea_whole") / "out"
    assert main([*SEA, "--scatter", str(scatter / "sc.csv"), "--out", str(out)]) == 0
    return out


@pytest.fixture(scope="module")
def rao_whole(tmp_path_factory):
    out = tmp_path_factory.mktemp("rao_whole") / "out"
    assert main([*RAO, "--out", str(out)]) == 0
    return out


# --- 1. a resume never mixes two runs ------------------------------------------------------
def test_sea_states_resume_with_another_dt_then_plain_resume_is_the_plain_run(
        tmp_path, capsys, caplog, scatter, sea_whole):
    """The issue's case: --resume --dt 0.4, then a plain --resume: every file is the
    plain run's again (the series of the dt run are not taken for the journal's rows)."""
    out = tmp_path / "out"
    shutil.copytree(sea_whole, out)
    sc = str(scatter / "sc.csv")
    _ok([*SEA, "--scatter", sc, "--out", out, "--resume", "--dt", "0.4"], capsys)
    with xr.open_dataset(out / "vbm_a.nc") as ds:
        assert ds.attrs["dt"] == 0.4
    assert "0.4" in (out / "sea_states.csv").read_text()
    _ok([*SEA, "--scatter", sc, "--out", out, "--resume"], capsys)
    assert "vbm_a.nc holds another run's series (differing: dt)" in caplog.text
    files = ("sea_states.csv", "short_term.csv", "vbm_a.csv", "vbm_b.csv", "loads_a.csv")
    assert _text(out, *files) == _text(sea_whole, *files)
    with xr.open_dataset(out / "vbm_a.nc") as ds, xr.open_dataset(sea_whole / "vbm_a.nc") as ref:
        assert ds.attrs["dt"] == ref.attrs["dt"] == 0.2
        assert (ds["M"].values == ref["M"].values).all()


@pytest.mark.parametrize("damage", ["nc missing", "csv missing", "nc truncated",
                                    "nc of another run"])
def test_sea_states_resume_reruns_a_point_whose_files_are_not_its_own(
        tmp_path, capsys, caplog, scatter, sea_whole, damage):
    out = tmp_path / "out"
    shutil.copytree(sea_whole, out)
    sc = str(scatter / "sc.csv")
    if damage == "nc missing":
        (out / "vbm_a.nc").unlink()                          # today: [Errno 2]
    elif damage == "csv missing":
        (out / "vbm_a.csv").unlink()
    elif damage == "nc truncated":
        data = (out / "vbm_a.nc").read_bytes()
        (out / "vbm_a.nc").write_bytes(data[:len(data) // 3])
    else:                                  # the series of b under a's name
        shutil.copy(out / "vbm_b.nc", out / "vbm_a.nc")
    n_before = len(_lines(out / "sea_states.jsonl"))
    _ok([*SEA, "--scatter", sc, "--out", out, "--resume"], capsys)
    assert "sea state 'a' is run again" in caplog.text
    assert len(_lines(out / "sea_states.jsonl")) == n_before + 1      # a alone ran again
    files = ("sea_states.csv", "short_term.csv", "vbm_a.csv", "loads_a.csv")
    assert _text(out, *files) == _text(sea_whole, *files)


def test_sea_states_resume_after_a_scatter_row_changed_under_its_name(
        tmp_path, capsys, scatter, sea_whole):
    """The same name, another Hs: the record is another point, run again (not the old
    statistics under the new row)."""
    out = tmp_path / "out"
    shutil.copytree(sea_whole, out)
    sc = tmp_path / "sc.csv"
    sc.write_text(SCATTER.replace("3.0,10.0,180,120,a", "3.5,10.0,180,120,a"))
    _ok([*SEA, "--scatter", sc, "--out", out, "--resume"], capsys)
    assert len(_lines(out / "sea_states.jsonl")) == 3              # a alone ran again
    fresh = tmp_path / "fresh"
    _ok([*SEA, "--scatter", sc, "--out", fresh], capsys)
    files = ("sea_states.csv", "short_term.csv", "vbm_a.csv", "vbm_b.csv")
    assert _text(out, *files) == _text(fresh, *files)


def test_sea_states_no_analysis_names_design_files_of_an_earlier_run(
        tmp_path, capsys, caplog, scatter, sea_whole):
    """--no-analysis after a run with the design values: the short-term tables left
    there are named as an earlier run's (the series are this run's)."""
    out = tmp_path / "out"
    shutil.copytree(sea_whole, out)
    _ok([*SEA, "--scatter", scatter / "sc.csv", "--out", out, "--resume", "--dt", "0.4",
         "--no-analysis"], capsys)
    assert "short_term.csv, " in caplog.text and "loads_a.csv" in caplog.text
    assert "from an earlier run" in caplog.text
    assert _text(out, "short_term.csv") == _text(sea_whole, "short_term.csv")   # kept


def _points(lines) -> int:
    """How many lines are whole journal points."""
    n = 0
    for ln in lines:
        try:
            item = json.loads(ln)
        except ValueError:
            continue
        n += isinstance(item, dict) and isinstance(item.get("key"), str)
    return n


def _doctor_journal(path, edit):
    """Rewrite every line of a journal with ``edit(item)``."""
    items = [json.loads(ln) for ln in _lines(path)]
    for it in items:
        edit(it)
    Path(path).write_text("".join(json.dumps(it) + "\n" for it in items))


def test_rao_resume_after_an_upgrade_reruns_every_point(tmp_path, capsys, rao_whole):
    """A journal of another code version (its key's 'code') is not taken: the resumed
    rao.csv is this version's, not the journal's numbers."""
    out = tmp_path / "out"
    shutil.copytree(rao_whole, out)
    (out / "rao.csv").unlink()

    def old_version(it):
        key = json.loads(it["key"])
        key["code"] = "0.0.1+0123456789"
        it["key"] = json.dumps(key, sort_keys=True)
        it["row"]["step_size"] = 0.123                      # what the old version ran
    _doctor_journal(out / "rao.jsonl", old_version)
    _ok([*RAO, "--out", out, "--resume"], capsys)
    assert len(_lines(out / "rao.jsonl")) == 4                # two old + two new points
    assert (out / "rao.csv").read_text() == (rao_whole / "rao.csv").read_text()


def test_rao_journal_key_holds_the_resolved_settings(rao_whole):
    from hydroelastic.studies.journal import code_version
    for ln in _lines(rao_whole / "rao.jsonl"):
        key = json.loads(json.loads(ln)["key"])
        assert isinstance(key["dt"], float) and key["dt"] > 0            # not null
        assert key["wave_amplitude"] > 0 and key["deflection_x"]
        assert key["code"] == code_version()


def test_rao_resume_with_another_dt_never_mixes_steps(tmp_path, capsys, rao_whole):
    out = tmp_path / "out"
    shutil.copytree(rao_whole, out)
    _ok([*RAO, "--out", out, "--resume", "--dt", "0.1"], capsys)
    steps = {ln.split(",")[3] for ln in _lines(out / "rao.csv")[1:]}
    assert steps == {"0.1"}
    _ok([*RAO, "--out", out, "--resume"], capsys)           # back: nothing runs again
    assert len(_lines(out / "rao.jsonl")) == 4
    assert (out / "rao.csv").read_text() == (rao_whole / "rao.csv").read_text()


@pytest.mark.parametrize("damage", ["truncated last line", "binary garbage", "not a point",
                                    "empty lines"])
def test_rao_resume_of_a_broken_journal(tmp_path, capsys, caplog, rao_whole, damage):
    """A broken line is skipped with a warning (its point runs again), the next point is
    appended on a line of its own, and a second resume runs nothing."""
    out = tmp_path / "out"
    shutil.copytree(rao_whole, out)
    (out / "rao.csv").unlink()
    j = out / "rao.jsonl"
    first, last = _lines(j)
    if damage == "truncated last line":       # a kill or a full disk mid-write
        j.write_text(first + "\n" + last[:len(last) // 2])
    elif damage == "binary garbage":
        j.write_bytes((first + "\n").encode() + b"\xff\xfe\x00garbage\x80\n")
    elif damage == "not a point":
        j.write_text(first + "\n" + json.dumps({"key": 5, "row": []}) + "\n[1, 2]\n")
    else:
        j.write_text("\n" + first + "\n\n   \n")
    _ok([*RAO, "--out", out, "--resume"], capsys)
    if damage != "empty lines":
        assert "is incomplete or broken" in caplog.text and "skipped" in caplog.text
    lines = _lines(j)
    assert _points(lines) == 2 and _points(lines[-1:]) == 1     # whole, on its own line
    assert (out / "rao.csv").read_text() == (rao_whole / "rao.csv").read_text()
    n = len(lines)
    _ok([*RAO, "--out", out, "--resume"], capsys)
    assert len(_lines(j)) == n                                  # nothing ran again


def test_long_term_refuses_a_sea_states_folder_of_another_structure(tmp_path, capsys, scatter,
                                                                    other_run):
    long = str(scatter / "long.csv")
    fem, modal = tmp_path / "fem", tmp_path / "modal"
    _ok([*SEA, "--scatter", scatter / "sc.csv", "--structure", "fem", "--out", fem], capsys)
    _refused(["long-term", "--scatter", "standin-nns", "--sea-states", fem, "--out",
              tmp_path / "lt"], capsys, "was run with --structure fem",
             "this long term is --structure modal")
    assert not (tmp_path / "lt").exists()                      # refused before the work
    _ok([*SEA, "--scatter", long, "--out", modal], capsys)
    _ok(["long-term", "--scatter", "standin-nns", "--partial-spectra", "--sea-states", modal,
         "--out", tmp_path / "lt"], capsys)
    assert (tmp_path / "lt" / "return_values_td.csv").is_file()
    _foreign_lock(modal / LOCK_NAME, other_run.pid)           # a run still writing it
    _refused(["long-term", "--scatter", "standin-nns", "--partial-spectra", "--sea-states",
              modal, "--out", tmp_path / "lt3"], capsys, "is being written by a running run",
             f"pid {other_run.pid}")
    (modal / LOCK_NAME).unlink()
    # another case (its key in the record's journal_key), a missing record
    other = tmp_path / "other"
    shutil.copytree(modal, other)
    with xr.open_dataset(other / "vbm_a.nc") as ds:
        ds = ds.load()
    key = json.loads(ds.attrs["journal_key"])
    key["case"] = "0123456789abcdef"
    ds.attrs["journal_key"] = json.dumps(key, sort_keys=True)
    ds.to_netcdf(other / "vbm_a.nc")
    _refused(["long-term", "--scatter", "standin-nns", "--sea-states", other, "--out",
              tmp_path / "lt2"], capsys, "sea state 'a' was run for another case")
    (other / "vbm_a.nc").unlink()
    _refused(["long-term", "--scatter", "standin-nns", "--sea-states", other, "--out",
              tmp_path / "lt2"], capsys, "has no readable vbm_a.nc")


# --- 2. one output folder, one run at a time -----------------------------------------------
@pytest.fixture(scope="module")
def other_run():
    """A live process that is not this one (the holder of a foreign lock)."""
    p = subprocess.Popen(["sleep", "300"])
    yield p
    p.kill()
    p.wait()


def _foreign_lock(path, pid, **extra):
    from hydroelastic.cli.outlock import _proc_start
    owner = dict(pid=pid, start=_proc_start(pid)[1], host=os.uname().nodename,
                 command="hydroelastic rao --out elsewhere", since="2026-12-23 20:00:00 UTC")
    owner.update(extra)
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text(json.dumps(owner))


@pytest.mark.parametrize("argv, lock", [
    (RAO, LOCK_NAME),
    (["sea-states", "--scatter", "SCATTER"], LOCK_NAME),
    (["run", "--structure", "modal"], LOCK_NAME),
    (["coupling-study", "--steps", "25"], LOCK_NAME),
    (["long-term", "--scatter", "standin-nns"], LOCK_NAME),
    (["fatigue", "--scatter", "standin-nns", "--section-modulus", "30"], LOCK_NAME),
    (["demo"], LOCK_NAME),
    (["plots"], LOCK_NAME),
    (["reference", "--lambda-over-L", "1.0"], LOCK_NAME),
    (["export-database", "--format", "wamit"], LOCK_NAME),
    (["build", "--structure", "modal", "--no-hydro"], LOCK_NAME),
    (["convergence", "--steps", "20"], ".conv.csv.lock"),
    (["modes"], ".modes.csv.lock"),
])
def test_a_folder_in_use_by_another_run_is_refused(tmp_path, capsys, other_run, scatter,
                                                   argv, lock):
    out = tmp_path / "out"
    target = out / ("conv.csv" if "conv" in lock else "modes.csv" if "modes" in lock else "")
    _foreign_lock(out / lock, other_run.pid)
    (out / "rao.jsonl").write_text("the other run's journal\n")
    argv = [str(scatter / "sc.csv") if a == "SCATTER" else a for a in argv]
    _refused([*argv, "--out", target if lock != LOCK_NAME else out], capsys,
             "is in use by another run", f"pid {other_run.pid}",
             "hydroelastic rao --out elsewhere")
    assert sorted(p.name for p in out.iterdir()) == sorted([lock, "rao.jsonl"])
    assert (out / "rao.jsonl").read_text() == "the other run's journal\n"
    assert json.loads((out / lock).read_text())["pid"] == other_run.pid


def test_a_folder_in_use_is_refused_through_a_symlink(tmp_path, capsys, other_run):
    real, link = tmp_path / "real", tmp_path / "link"
    _foreign_lock(real / LOCK_NAME, other_run.pid)
    link.symlink_to(real, target_is_directory=True)
    _refused(["reference", "--lambda-over-L", "1.0", "--out", link], capsys,
             "is in use by another run", f"pid {other_run.pid}")
    assert sorted(p.name for p in real.iterdir()) == [LOCK_NAME]


@pytest.mark.parametrize("owner", ["exited", "pid reused", "garbage", "empty"])
def test_a_stale_lock_is_taken_over(tmp_path, capsys, caplog, owner):
    out = tmp_path / "out"
    if owner == "exited":
        p = subprocess.Popen(["true"])
        p.wait()
        _foreign_lock(out / LOCK_NAME, os.getpid())
        lock = json.loads((out / LOCK_NAME).read_text())
        (out / LOCK_NAME).write_text(json.dumps(dict(lock, pid=p.pid)))
    elif owner == "pid reused":        # a live pid, but another process than the owner
        _foreign_lock(out / LOCK_NAME, os.getpid(), start="1")
    else:
        out.mkdir()
        (out / LOCK_NAME).write_text("{not json" if owner == "garbage" else "")
    ref = ["reference", "--structure", "modal", "--lambda-over-L", "1.0"]
    _ok([*ref, "--out", out], capsys)
    assert "is stale (that process is gone): taken over" in caplog.text
    assert not (out / LOCK_NAME).exists()                       # released at the end
    _ok([*ref, "--out", tmp_path / "fresh"], capsys)
    assert _text(out, "reference.csv") == _text(tmp_path / "fresh", "reference.csv")


def _start(args, cwd):
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    return subprocess.Popen([sys.executable, "-m", "hydroelastic", *map(str, args)], cwd=cwd,
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)


def _wait_for(predicate, timeout, what):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if predicate():
            return
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}")


def test_two_concurrent_runs_into_one_folder(tmp_path):
    """The second run is refused at once with the first's pid and command; the first
    finishes undisturbed, its journal whole."""
    out = tmp_path / "out"
    six = ["rao", "--structure", "modal", "--lambda-over-L", "0.8,1.0,1.2,1.5,2.0",
           "--processes", "1"]
    first = _start([*six, "--out", out], tmp_path)
    _wait_for(lambda: (out / LOCK_NAME).exists() or first.poll() is not None, 60, "the lock")
    assert first.poll() is None, "the first run ended before the second could start"
    os.kill(first.pid, signal.SIGSTOP)     # held mid-run: the second surely meets it
    try:
        second = subprocess.run([sys.executable, "-m", "hydroelastic", *RAO, "--out",
                                 str(out)], cwd=tmp_path, capture_output=True, text=True,
                                timeout=120)
    finally:
        os.kill(first.pid, signal.SIGCONT)
    _, err1 = first.communicate(timeout=300)
    assert first.returncode == 0, err1[-2000:]
    assert second.returncode == 2, second.stderr[-2000:]
    line = second.stderr.strip()
    assert "\n" not in line and "Traceback" not in line
    assert f"is in use by another run: pid {first.pid}" in line and "hydroelastic rao" in line
    assert len(_lines(out / "rao.jsonl")) == 5 == len(_lines(out / "rao.csv")) - 1
    assert not (out / LOCK_NAME).exists()


def _race(lock, barrier):
    from hydroelastic.cli import outlock
    outlock._HELD.clear()                      # a fresh process of its own
    barrier.wait()
    try:
        outlock.hold(lock)
        got = "held"
        time.sleep(1.0)                        # hold it while the others try
        outlock.release_all()
    except outlock.OutputBusy as err:
        got = str(err)
    (lock.parent / f"result.{os.getpid()}").write_text(got)
    os._exit(0)


def test_runs_starting_at_the_same_instant_take_the_lock_once(tmp_path):
    """Eight processes take one --out lock at once (the check and the take under the
    folder's flock): exactly one holds it, the seven others are refused."""
    import multiprocessing as mp
    ctx = mp.get_context("fork")
    barrier = ctx.Barrier(8)
    procs = [ctx.Process(target=_race, args=(tmp_path / LOCK_NAME, barrier))
             for _ in range(8)]
    for p in procs:
        p.start()
    for p in procs:
        p.join(timeout=60)
    got = [f.read_text() for f in tmp_path.glob("result.*")]
    assert len(got) == 8 and got.count("held") == 1, got
    assert all("is in use by another run" in g for g in got if g != "held")
    assert not (tmp_path / LOCK_NAME).exists()


# --- names from data: safe file stems ------------------------------------------------------
@pytest.mark.parametrize("rows, needle", [
    ("3,10,180,120,../../../escaped\n", "sea state '../../../escaped' (row 2 of sc.csv): "
                                        "the name is not allowed"),
    ("3,10,180,120,a/b\n", "sea state 'a/b' (row 2 of sc.csv): the name is not allowed"),
    ("3,10,180,120,/tmp/abs\n", "'/tmp/abs' (row 2 of sc.csv): the name is not allowed"),
    ("3,10,180,120,.hidden\n", "'.hidden' (row 2 of sc.csv): the name is not allowed"),
    ("3,10,180,120,two words\n", "'two words' (row 2 of sc.csv): the name is not allowed"),
    ("3,10,180,120," + "x" * 101 + "\n", "(row 2 of sc.csv): the name is not allowed"),
    ("3,10,180,120,a\n3,10,180,120,A\n", "sea state 'A' (row 3 of sc.csv): the name collides "
                                         "with row 2 of sc.csv as 'a'"),
    ("3,10,180,120,\u00c4\n3,10,180,120,\u00e4\n", "(row 3 of sc.csv): the name collides"),
    ("3,10,180,120,a\n3,10,180,120,a_s1\n", "sea state 'a_s1' (row 3 of sc.csv): the name "
                                            "collides with row 2"),
])
def test_scatter_names_are_safe_file_stems(tmp_path, capsys, rows, needle):
    work = tmp_path / "deep" / "er" / "work"
    work.mkdir(parents=True)
    head = "Hs,Tp,heading_deg,duration_s,name"
    if "a_s1" in rows:                           # a row of two seeds makes a_s0 and a_s1
        head += ",n_seeds"
        rows = rows.replace(",a\n", ",a,2\n").replace(",a_s1\n", ",a_s1,1\n")
    (work / "sc.csv").write_text(head + "\n" + rows)
    before = {p for p in tmp_path.rglob("*")}
    _refused([*SEA, "--scatter", work / "sc.csv", "--out", work / "out"], capsys, needle)
    new = {p for p in tmp_path.rglob("*")} - before
    assert not [p for p in new if p.is_file() and p.name != LOCK_NAME], new  # nothing written
    assert not list(tmp_path.rglob("*escaped*"))


# --- fault injection: SIGKILL, then --resume -----------------------------------------------
def _children(pid):
    try:
        with open(f"/proc/{pid}/task/{pid}/children") as fh:
            return [int(p) for p in fh.read().split()]
    except OSError:
        return []


KILL_RAO = ["rao", "--structure", "modal", "--lambda-over-L", "0.8,1.0,1.5",
            "--processes", "2"]


def test_sigkill_of_a_worker_during_rao_then_resume(tmp_path, capsys):
    out = tmp_path / "out"
    p = _start([*KILL_RAO, "--out", out], tmp_path)
    _wait_for(lambda: len(_lines(out / "rao.jsonl")) >= 1 or p.poll() is not None, 120,
              "the first point")
    workers = _children(p.pid)
    assert p.poll() is None and workers, p.communicate()[1][-2000:]
    os.kill(workers[0], signal.SIGKILL)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 1, err[-2000:]
    assert "Traceback" not in err and "internal error" not in err and "--resume" in err
    kept = len(_lines(out / "rao.jsonl"))
    assert 1 <= kept < 3 and not (out / "rao.csv").exists()
    # the resume and the uninterrupted run in-process, one after the other (the same
    # code, even if the source tree changes while the tests run: then the resume runs
    # every point again, as after an upgrade)
    _ok([*KILL_RAO, "--out", out, "--resume"], capsys)
    assert len(_lines(out / "rao.jsonl")) >= 3
    _ok([*KILL_RAO, "--out", tmp_path / "whole"], capsys)
    assert _text(out, "rao.csv") == _text(tmp_path / "whole", "rao.csv")


def test_sigkill_of_sea_states_then_resume(tmp_path, capsys, caplog):
    """SIGKILL of the whole run (parent and workers): the finished records are kept,
    the lock left behind is stale, --resume takes it over and the files equal an
    uninterrupted run's."""
    sc = tmp_path / "sc.csv"
    sc.write_text("Hs,Tp,heading_deg,duration_s,name\n" + "".join(
        f"{2 + 0.5 * k},{10 + k},180,300,s{k}\n" for k in range(4)))
    args = ["sea-states", "--scatter", sc, "--processes", "2", "--no-analysis"]
    out = tmp_path / "out"
    p = _start([*args, "--out", out], tmp_path)
    _wait_for(lambda: len(_lines(out / "sea_states.jsonl")) >= 1 or p.poll() is not None, 120,
              "the first sea state")
    assert p.poll() is None, p.communicate()[1][-2000:]
    os.killpg(p.pid, signal.SIGKILL)
    p.communicate(timeout=60)
    assert (out / LOCK_NAME).exists()                         # left behind: stale
    assert 1 <= len(_lines(out / "sea_states.jsonl")) < 4
    _ok([*args, "--out", out, "--resume"], capsys)
    assert "is stale (that process is gone): taken over" in caplog.text
    assert not (out / LOCK_NAME).exists()
    _ok([*args, "--out", tmp_path / "whole"], capsys)
    files = ["sea_states.csv"] + [f"vbm_s{k}.csv" for k in range(4)]
    assert _text(out, *files) == _text(tmp_path / "whole", *files)


def test_long_term_of_records_too_short_for_a_weibull_fit(tmp_path, capsys, scatter):
    """120 s records hold fewer than 10 peaks: no Weibull fit (NaN); the time-domain long
    term says which sea state and what to give (it failed with 'The function value at x =
    0.5 is NaN')."""
    short = tmp_path / "short"
    _ok([*SEA, "--scatter", scatter / "sc.csv", "--out", short], capsys)
    _refused(["long-term", "--scatter", "standin-nns", "--partial-spectra", "--sea-states",
              short, "--out", tmp_path / "lt"], capsys, "has no Weibull fit",
             "the fit needs at least 10", "a longer duration_s")
