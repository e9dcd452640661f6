"""Batch bookkeeping under faults, without kernels: a fake report runner stands in for papermill.

The runner writes what a finished report writes (an executed notebook and
``summary.json``), so everything else (fingerprints, ``run.json`` with output
hashes, HTML export, the index, the lock) is the real code.  Faults are real
too: a SIGKILLed batch process, a folder that cannot be created, a truncated
report, a second batch started while the first runs.  The tests that start
processes of their own are marked slow (each child imports the package).
"""

from __future__ import annotations

import dataclasses
import json
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import nbformat
import pytest

from fracgrasp.reports import batch, index, notebooks

TINY = {"map_positions": 3, "map_orientations": 3, "n_sides": 8}
HERE = Path(__file__).resolve().parent


def fake_report(template, output, parameters, timeout=None):
    """A report runner with papermill's signature: writes an executed notebook and its summary.

    ``FAKE_CALLS`` (a file) gets one line per report run; ``FAKE_KILL`` names a crop whose
    report kills its own process half-way (after the notebook, before the summary);
    ``FAKE_EXIT`` one whose worker process exits; ``FAKE_RELEASE`` a file each report waits
    for (at most a minute), so a test decides when a batch may finish.
    """
    name = parameters["crop_name"]
    if os.environ.get("FAKE_CALLS"):
        with open(os.environ["FAKE_CALLS"], "a") as fh:
            fh.write(name + "\n")
    release = os.environ.get("FAKE_RELEASE")
    deadline = time.monotonic() + 60
    while release and not os.path.exists(release) and time.monotonic() < deadline:
        time.sleep(0.05)
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_markdown_cell(f"# Harvest report: {name}\n\n" + "text " * 200)]
    nbformat.write(nb, str(output))
    if os.environ.get("FAKE_KILL") == name:
        os.kill(os.getpid(), signal.SIGKILL)
    if os.environ.get("FAKE_EXIT") == name:
        os._exit(3)
    results = {"Q": 1.5, "strategy": "bend", "task_feasible": True}
    notebooks.write_summary(
        parameters["summary_path"], {"status": "ok", "results": results, "warnings": []}
    )
    return output


def _table(tmp_path, names, name="crops.csv"):
    path = tmp_path / name
    path.write_text("crop_name\n" + "".join(f"{n}\n" for n in names))
    return path


def _run(jobs, out, **kwargs):
    kwargs.setdefault("backend", "serial")
    options = batch.BatchOptions(code="code", progress=False, runner=fake_report, **kwargs)
    return batch.run_batch(jobs, out, options)


def _calls(path):
    return path.read_text().split() if path.is_file() else []


def _run_in_subprocess(table, out, env, backend="serial"):
    """A batch in its own process (so it can be killed), with the fake runner."""
    script = textwrap.dedent(
        f"""
        import sys
        sys.path.insert(0, {str(HERE)!r})
        from test_batch_faults import TINY, fake_report
        from fracgrasp.reports import batch
        from fracgrasp.reports import index
        from fracgrasp.reports import notebooks
        jobs = batch.crop_jobs({str(table)!r}, overrides=TINY)
        try:
            batch.run_batch(jobs, {str(out)!r}, batch.BatchOptions({backend!r}, code="code",
                            progress=False, runner=fake_report))
        except index.BatchLockedError as exc:
            print(exc, file=sys.stderr)
            sys.exit(2)
        """
    )
    return subprocess.Popen(
        [sys.executable, "-c", script],
        env={**os.environ, **env},
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _linked_reports_are_intact(out):
    for row in index.read_index(out):
        if row["report"]:
            folder = out / Path(row["report"]).parent
            run = json.loads((folder / "run.json").read_text())
            assert batch.outputs_intact(folder, run["outputs"]), row["crop"]
            assert (out / row["report"]).stat().st_size > 0


@pytest.mark.slow  # separate processes, each importing the package
def test_killed_batch_unwritable_folder_and_truncated_report_then_rerun(tmp_path):
    table = _table(tmp_path, ["done1", "done2", "killed", "never", "blocked"])
    out = tmp_path / "out"
    calls = tmp_path / "calls.txt"
    # 1. the batch process is killed (SIGKILL, nothing can clean up) in the middle of 'killed'
    proc = _run_in_subprocess(table, out, {"FAKE_KILL": "killed", "FAKE_CALLS": str(calls)})
    proc.communicate(timeout=120)
    assert proc.returncode == -signal.SIGKILL
    assert _calls(calls) == ["done1", "done2", "killed"]
    after_crash = {r["crop"]: r["status"] for r in index.read_index(out)}
    assert after_crash == {
        "done1": "ok",
        "done2": "ok",
        "killed": "pending",
        "never": "pending",
        "blocked": "pending",
    }
    assert not (out / "killed" / "run.json").exists()  # half a report is not a finished one
    # 2. faults between the runs: a truncated finished report, a folder that cannot be made
    html = out / "done2" / "done2.html"
    html.write_bytes(html.read_bytes()[: html.stat().st_size // 2])
    (out / "blocked").write_text("a file where the report folder should be")
    done1_run = (out / "done1" / "run.json").stat().st_mtime_ns
    # 3. rerun: only the truncated, the killed and the never-started reports run
    calls.unlink()
    os.environ["FAKE_CALLS"] = str(calls)
    try:
        results = _run(batch.crop_jobs(table, overrides=TINY), out)
    finally:
        del os.environ["FAKE_CALLS"]
    assert _calls(calls) == ["done2", "killed", "never"]
    assert {r.name: r.skipped for r in results}["done1"] is True
    assert (out / "done1" / "run.json").stat().st_mtime_ns == done1_run
    rows = {r["crop"]: r for r in index.read_index(out)}
    assert list(rows) == ["done1", "done2", "killed", "never", "blocked"]
    assert [r["status"] for r in rows.values()] == ["ok", "ok", "ok", "ok", "failed"]
    assert rows["blocked"]["report"] == ""
    assert rows["blocked"]["error"].startswith(f"cannot write the report folder {out / 'blocked'}")
    _linked_reports_are_intact(out)
    assert html.stat().st_size > 0 and "Harvest report: done2" in html.read_text()


@pytest.mark.slow  # separate processes, each importing the package
def test_a_dead_worker_fails_its_report_and_the_batch_goes_on(tmp_path):
    table = _table(tmp_path, ["a", "dies", "b"])
    out = tmp_path / "out"
    calls = tmp_path / "calls.txt"
    os.environ.update(FAKE_EXIT="dies", FAKE_CALLS=str(calls))  # spawned workers inherit it
    try:
        results = _run(batch.crop_jobs(table, overrides=TINY), out, backend="local", workers=2)
    finally:
        del os.environ["FAKE_EXIT"], os.environ["FAKE_CALLS"]
    by_name = {r.name: r for r in results}
    # the dead worker broke the pool under the others; they were run again and finished
    assert by_name["a"].status == "ok" and by_name["b"].status == "ok"
    assert by_name["dies"].status == "failed"
    assert "the worker running this report stopped" in by_name["dies"].error
    assert "also when run again on its own" in by_name["dies"].error
    assert _calls(calls).count("dies") == 2  # once in the pool, once alone
    assert [r["crop"] for r in index.read_index(out)] == ["a", "dies", "b"]
    # A rerun redoes what the dead worker took with it, and nothing finished.
    again = _run(batch.crop_jobs(table, overrides=TINY), out)
    assert {r.name: (r.status, r.skipped) for r in again}["a"] == ("ok", True)
    assert all(r.status == "ok" for r in again)
    _linked_reports_are_intact(out)


DAMAGES = {
    "truncated": lambda f: f.write_bytes(f.read_bytes()[:100]),
    "emptied": lambda f: f.write_bytes(b""),
    "deleted": lambda f: f.unlink(),
}
"""What can happen to a written report's page between two runs."""


# a truncated page in the default tier, an emptied and a deleted one in the slow tier
@pytest.mark.parametrize(
    "damages", [("truncated",), pytest.param(("emptied", "deleted"), marks=pytest.mark.slow)]
)
def test_a_report_whose_output_is_truncated_or_deleted_is_redone_not_linked(tmp_path, damages):
    table = _table(tmp_path, ["a"])
    out = tmp_path / "out"
    _run(batch.crop_jobs(table, overrides=TINY), out)
    for name in damages:
        DAMAGES[name](out / "a" / "a.html")
        (res,) = _run(batch.crop_jobs(table, overrides=TINY), out)
        assert not res.skipped and res.status == "ok"
        _linked_reports_are_intact(out)
    (res,) = _run(batch.crop_jobs(table, overrides=TINY), out)
    assert res.skipped  # intact now, so unchanged


def test_crop_names_cannot_escape_out_or_collide_with_the_index(tmp_path):
    table = _table(tmp_path, ["..", "index.csv", "index.html"])
    out = tmp_path / "batch"
    results = _run(batch.crop_jobs(table, overrides=TINY), out)
    assert [r.status for r in results] == ["ok", "ok", "ok"]
    assert sorted(p.name for p in out.iterdir() if not p.name.startswith(".")) == [
        "index.csv",
        "index.csv_report",
        "index.html",
        "index.html_report",
        "report",
    ]
    assert not (tmp_path / "report").exists() and not (tmp_path / "run.json").exists()
    rows = index.read_index(out)
    assert [r["crop"] for r in rows] == ["..", "index.csv", "index.html"]
    assert [r["report"] for r in rows] == [
        "report/report.html",
        "index.csv_report/index.csv_report.html",
        "index.html_report/index.html_report.html",
    ]


@pytest.mark.parametrize(
    ("field", "value"), [("backend", "slurm"), ("workers", 0), ("connect_timeout", -1.0)]
)
def test_batch_options_name_the_bad_field_and_value(field, value):
    with pytest.raises(
        index.BatchSetupError, match=rf"{field}.*{value!r}".replace("workers", "--workers")
    ):
        batch.BatchOptions(**{field: value})


def test_two_jobs_that_differ_only_in_case_are_refused_before_running(tmp_path):
    jobs = [batch.ReportJob("Tomato", {}), batch.ReportJob("tomato", {})]
    with pytest.raises(index.BatchSetupError, match="'Tomato' and 'tomato' would share"):
        _run(jobs, tmp_path / "out")
    assert not (tmp_path / "out").exists()


def test_a_bad_row_fails_in_the_index_without_running_its_report(tmp_path):
    path = tmp_path / "crops.csv"
    path.write_text(
        "crop_name,stem_radius_mm,stem_radius_mm_src\ngood,1.5,x\nbad,-1,x\ngood2,2,x\n"
    )
    calls = tmp_path / "calls.txt"
    os.environ["FAKE_CALLS"] = str(calls)
    try:
        results = _run(batch.crop_jobs(path, overrides=TINY), tmp_path / "out")
    finally:
        del os.environ["FAKE_CALLS"]
    assert _calls(calls) == ["good", "good2"]
    assert [r.status for r in results] == ["ok", "failed", "ok"]
    assert results[1].error == (
        "CropParameterError: crops.csv line 3 (bad): stem_radius_mm must be positive, got -1.0"
    )


@pytest.mark.slow  # separate processes, each importing the package
def test_a_second_live_batch_on_the_same_folder_is_refused_and_the_first_ends_consistent(
    tmp_path,
):
    table = _table(tmp_path, ["a", "b", "c"])
    out = tmp_path / "out"
    release = tmp_path / "release"
    first = _run_in_subprocess(table, out, {"FAKE_RELEASE": str(release)})
    lock = out / index.LOCK_NAME
    deadline = time.monotonic() + 60
    while not (lock.is_file() and f"pid {first.pid} " in lock.read_text()):
        assert time.monotonic() < deadline and first.poll() is None, first.communicate()
        time.sleep(0.05)
    with pytest.raises(index.BatchLockedError) as info:
        _run(batch.crop_jobs(table, overrides=TINY), out)
    assert f"pid {first.pid} " in str(info.value) and "in use by another batch" in str(info.value)
    second = _run_in_subprocess(table, out, {})  # another process, through the same code
    _, err = second.communicate(timeout=120)
    assert second.returncode == 2 and "in use by another batch" in err
    assert first.poll() is None  # the first batch was running all along
    release.touch()
    first.communicate(timeout=120)
    assert first.returncode == 0
    rows = index.read_index(out)
    assert sorted(r["crop"] for r in rows) == ["a", "b", "c"]  # each once
    assert all(r["status"] == "ok" for r in rows)
    _linked_reports_are_intact(out)
    # the lock of a batch that has ended (its PID is dead) is taken over
    assert f"pid {first.pid} " in lock.read_text()
    results = _run(batch.crop_jobs(table, overrides=TINY), out)
    assert all(r.skipped for r in results)
    assert f"pid {os.getpid()} " in lock.read_text()


def test_index_writers_never_share_a_temporary_file(tmp_path):
    target = tmp_path / "index.csv"
    errors = []

    def writer(tag):
        try:
            for i in range(200):
                notebooks.write_atomic(target, f"{tag} {i}\n" * 50)
        except Exception as exc:  # a shared temp name makes os.replace fail in one writer
            errors.append(exc)

    threads = [threading.Thread(target=writer, args=(t,)) for t in "ab"]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert errors == []
    lines = target.read_text().splitlines()
    assert len(lines) == 50 and len(set(lines)) == 1  # one writer's whole text, not a mix
    assert [p.name for p in tmp_path.iterdir()] == ["index.csv"]  # no temporary left behind


def test_a_batch_of_only_bad_rows_starts_no_cluster_and_indexes_them(tmp_path, monkeypatch):
    def no_cluster(*args):
        raise AssertionError("a cluster was started for a batch with nothing to run")

    monkeypatch.setattr(batch, "_dask_client", no_cluster)
    path = tmp_path / "crops.csv"
    path.write_text("crop_name,stem_radius_mm,stem_radius_mm_src\nbad,-1,x\nworse,abc,x\n")
    results = _run(batch.crop_jobs(path, overrides=TINY), tmp_path / "out", backend="dask")
    assert [r.status for r in results] == ["failed", "failed"]
    assert "must be a number, got 'abc'" in results[1].error
    assert [r["status"] for r in index.read_index(tmp_path / "out")] == ["failed", "failed"]


def test_a_report_whose_template_is_missing_fails_in_words_instead_of_raising(tmp_path):
    job = batch.ReportJob("a", {"crop_name": "a"})
    template = tmp_path / "no_such_template.ipynb"
    res = batch.execute_job(job, tmp_path / "out", template, "code", runner=fake_report)
    assert res.status == "failed" and res.error.startswith("cannot read the report's inputs: ")
    assert "no_such_template.ipynb" in res.error


@pytest.mark.parametrize(
    "damage",
    [
        "not json at all",
        '{"status": "weird", "fingerprint": "%s"}',
        '{"status": "failed", "error": null, "fingerprint": "%s"}',
        "[1, 2]",
    ],
)
def test_a_damaged_run_json_reruns_the_report_instead_of_crashing(tmp_path, damage):
    table = _table(tmp_path, ["a"])
    out = tmp_path / "out"
    (first,) = _run(batch.crop_jobs(table, overrides=TINY), out)
    text = damage % first.fingerprint if "%s" in damage else damage
    (out / "a" / "run.json").write_text(text)
    (res,) = _run(batch.crop_jobs(table, overrides=TINY), out)
    assert res.status == "ok" and not res.skipped
    assert json.loads((out / "a" / "run.json").read_text())["status"] == "ok"


def test_job_results_are_ok_or_failed_with_words():
    with pytest.raises(ValueError, match="status must be 'ok' or 'failed'"):
        index.JobResult("a", "pending", None, {}, None, "", False, 0.0)
    with pytest.raises(ValueError, match="a failed job needs its error in words"):
        index.JobResult("a", "failed", "", {}, None, "", False, 0.0)


# -- issue 20: the books of a batch under every fault ------------------------------------


def _cli_in_subprocess(argv, env):
    """``fracgrasp <argv>`` in its own session (a terminal's Ctrl-C reaches its whole group),
    with the fake runner as the default of every batch."""
    script = textwrap.dedent(
        f"""
        import functools, signal, sys
        # as in a terminal: a test run started in the background (CI, nohup, "cmd &") ignores
        # SIGINT, the ignore is inherited, and Python then installs no KeyboardInterrupt
        signal.signal(signal.SIGINT, signal.default_int_handler)
        sys.path.insert(0, {str(HERE)!r})
        from test_batch_faults import fake_report
        from fracgrasp import __main__
        from fracgrasp.reports import batch
        batch.BatchOptions = functools.partial(batch.BatchOptions, runner=fake_report, code="code")
        sys.argv = ["fracgrasp", *{list(argv)!r}]  # main() reads the command line, as installed
        sys.exit(__main__.main())
        """
    )
    return subprocess.Popen(
        [sys.executable, "-c", script],
        env={**os.environ, **env},
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )


def _wait_for(condition, proc, seconds=120.0):
    deadline = time.monotonic() + seconds
    while not condition():
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.05)


@pytest.mark.slow  # a batch process (and its workers) importing the package
@pytest.mark.parametrize("backend", ["serial", "local", "dask", "dask --processes"])
def test_ctrl_c_stops_at_once_starts_nothing_and_leaves_true_books(tmp_path, backend):
    names = ["done", "a", "b", "c", "d"]
    table = _table(tmp_path, names)
    out = tmp_path / "out"
    calls = tmp_path / "calls.txt"
    # 'done' finished in an earlier batch; this one redoes nothing for it
    os.environ["FAKE_CALLS"] = str(calls)
    try:
        _run(batch.crop_jobs(table, ["done"], overrides=TINY), out)
    finally:
        del os.environ["FAKE_CALLS"]
    calls.unlink()
    argv = ["batch", str(table), "--out", str(out), "--backend", *backend.split(), "--workers"]
    argv += ["2", "--quiet"] + [f"--set={k}={v}" for k, v in TINY.items()]
    env = {"FAKE_CALLS": str(calls), "FAKE_RELEASE": str(tmp_path / "never")}
    proc = _cli_in_subprocess(argv, env)
    try:
        running = 1 if backend == "serial" else 2
        _wait_for(lambda: len(_calls(calls)) == running, proc)
        time.sleep(0.5)  # the reports are under way
        assert {r["crop"]: r["status"] for r in index.read_index(out)} == {
            "done": "ok",
            **{n: "pending" for n in names[1:]},
        }
        sent = time.monotonic()
        os.killpg(proc.pid, signal.SIGINT)  # what a terminal's Ctrl-C does
        _, err = proc.communicate(timeout=60)
        seconds = time.monotonic() - sent
    finally:  # a batch that missed the Ctrl-C waits for its fake reports forever: end it
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    print(f"{backend}: Ctrl-C to exit in {seconds:.2f} s (load {os.getloadavg()[0]:.1f})")
    assert proc.returncode == 130, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err  # one line, no traceback (of the batch or of a worker)
    assert lines[0].startswith("fracgrasp batch: interrupted (Ctrl-C): 1 of 5 report(s) finished")
    assert seconds < 5.0
    time.sleep(1.0)
    assert len(_calls(calls)) == running  # nothing was started after the Ctrl-C
    rows = {r["crop"]: r for r in index.read_index(out)}
    assert [r["status"] for r in rows.values()] == ["ok"] + ["interrupted"] * 4
    assert all("Ctrl-C" in r["error"] for r in list(rows.values())[1:])
    assert rows["done"]["report"] == "done/done.html"
    _linked_reports_are_intact(out)
    assert not any((out / n / "run.json").exists() for n in names[1:])
    # a rerun does what is missing, and only that
    calls.unlink()
    os.environ["FAKE_CALLS"] = str(calls)
    try:
        again = _run(batch.crop_jobs(table, overrides=TINY), out)
    finally:
        del os.environ["FAKE_CALLS"]
    assert _calls(calls) == names[1:]
    assert [r.skipped for r in again] == [True, False, False, False, False]
    assert [r["status"] for r in index.read_index(out)] == ["ok"] * 5


def test_the_index_is_written_when_the_batch_starts_every_row_pending(tmp_path):
    path = tmp_path / "crops.csv"
    path.write_text("crop_name,stem_radius_mm,stem_radius_mm_src\na,1.5,x\nbad,-1,x\nb,2,x\n")
    out = tmp_path / "out"
    seen = []

    def looking_runner(template, output, parameters, timeout=None):
        # what a person opening the index while the first report runs sees
        seen.append({r["crop"]: r["status"] for r in index.read_index(out)})
        return fake_report(template, output, parameters, timeout)

    options = batch.BatchOptions("serial", code="code", progress=False, runner=looking_runner)
    batch.run_batch(batch.crop_jobs(path, overrides=TINY), out, options)
    assert seen == [
        {"a": "pending", "bad": "failed", "b": "pending"},
        {"a": "ok", "bad": "failed", "b": "pending"},
    ]
    assert "2 pending" not in (out / "index.html").read_text()


def test_the_index_of_a_folder_keeps_the_rows_of_earlier_batches(tmp_path):
    table = _table(tmp_path, ["a", "b", "c", "d"])
    out = tmp_path / "out"
    _run(batch.crop_jobs(table, ["a", "b"], overrides=TINY), out)
    _run(batch.crop_jobs(table, ["c"], overrides=TINY), out)
    (again,) = _run(batch.crop_jobs(table, ["b"], overrides=TINY), out)
    assert again.skipped
    rows = index.read_index(out)
    assert [(r["crop"], r["status"]) for r in rows] == [("a", "ok"), ("b", "ok"), ("c", "ok")]
    assert [r["report"] for r in rows] == ["a/a.html", "b/b.html", "c/c.html"]
    _linked_reports_are_intact(out)
    page = (out / "index.html").read_text()
    assert all(f'href="{n}/{n}.html"' in page for n in "abc")
    # a row whose report was damaged since is not linked, and says so
    (out / "a" / "a.html").write_text("cut")
    _run(batch.crop_jobs(table, ["d"], overrides=TINY), out)
    rows = {r["crop"]: r for r in index.read_index(out)}
    assert list(rows) == ["a", "b", "c", "d"]
    assert rows["a"]["status"] == "interrupted" and rows["a"]["report"] == ""
    assert "missing or damaged" in rows["a"]["error"]
    assert rows["b"]["status"] == rows["c"]["status"] == rows["d"]["status"] == "ok"


def test_a_row_an_earlier_batch_left_pending_is_interrupted_not_pending(tmp_path):
    table = _table(tmp_path, ["a", "b"])
    out = tmp_path / "out"
    out.mkdir()
    # as a batch killed with -9 leaves it: the row of a report that never finished
    index.write_index([index.OpenRow("a", "pending")], out)
    _run(batch.crop_jobs(table, ["b"], overrides=TINY), out)
    rows = {r["crop"]: r for r in index.read_index(out)}
    assert rows["a"]["status"] == "interrupted" and "stopped before" in rows["a"]["error"]
    assert rows["b"]["status"] == "ok"


def _full_disk(monkeypatch, full):
    """Every new file under a folder in ``full`` (a set, changed by the test) is on a full disk:
    it opens on /dev/full, whose writes fail with ENOSPC, as a full file system's do."""
    real_open = os.open

    def fake_open(path, flags, mode=0o777, *args, **kwargs):
        if flags & os.O_CREAT and any(Path(path).is_relative_to(f) for f in full):
            return real_open("/dev/full", os.O_WRONLY)
        return real_open(path, flags, mode, *args, **kwargs)

    monkeypatch.setattr(os, "open", fake_open)


def test_a_full_disk_names_the_folder_and_leaves_a_consistent_index(tmp_path, monkeypatch):
    table = _table(tmp_path, ["a", "full", "b"])
    out = (tmp_path / "out").resolve()
    full: set[Path] = set()
    _full_disk(monkeypatch, full)

    def filling_runner(template, output, parameters, timeout=None):
        if parameters["crop_name"] == "full":
            full.add(out / "full")  # the disk fills while this report runs
        return fake_report(template, output, parameters, timeout)

    options = batch.BatchOptions("serial", code="code", progress=False, runner=filling_runner)
    results = batch.run_batch(batch.crop_jobs(table, overrides=TINY), out, options)
    assert [r.status for r in results] == ["ok", "failed", "ok"]
    assert results[1].error.startswith(f"cannot write the report folder {out / 'full'}: ")
    assert "No space left on device" in results[1].error
    rows = {r["crop"]: r for r in index.read_index(out)}
    assert [r["status"] for r in rows.values()] == ["ok", "failed", "ok"]
    assert rows["full"]["report"] == "" and not (out / "full" / "run.json").exists()

    # now the whole folder is full: the row fails in words, the last index cannot be written
    # (an error naming the folder, not a crash), and the pair on disk is the last whole one
    def filling_all(template, output, parameters, timeout=None):
        full.add(out)
        return fake_report(template, output, parameters, timeout)

    (out / "b" / "run.json").unlink()
    with pytest.raises(index.IndexWriteError, match=f"cannot write the index in {out} "):
        batch.run_batch(
            batch.crop_jobs(table, ["b"], overrides=TINY),
            out,
            dataclasses.replace(options, runner=filling_all),
        )
    # the index written when that batch started (b pending) is the last whole pair
    assert [r["status"] for r in index.read_index(out)] == ["ok", "failed", "pending"]
    assert "1 of 3 report(s) ok, 1 failed, 1 pending" in (out / "index.html").read_text()
    assert not [p.name for p in out.iterdir() if p.name.endswith(".tmp")]
    full.clear()
    # once there is room again, a rerun redoes what is missing and the books are whole
    options = dataclasses.replace(options, runner=fake_report)
    results = batch.run_batch(batch.crop_jobs(table, overrides=TINY), out, options)
    assert [r.status for r in results] == ["ok", "ok", "ok"]
    assert [r["status"] for r in index.read_index(out)] == ["ok", "ok", "ok"]
    _linked_reports_are_intact(out)


def test_the_command_line_says_the_index_could_not_be_written_in_one_line(
    tmp_path, monkeypatch, capsys
):
    from fracgrasp.__main__ import main

    table = _table(tmp_path, ["a"])
    out = (tmp_path / "out").resolve()
    full: set[Path] = set()
    _full_disk(monkeypatch, full)

    def filling_runner(template, output, parameters, timeout=None):
        full.add(out)
        return fake_report(template, output, parameters, timeout)

    real = batch.BatchOptions
    monkeypatch.setattr(
        batch, "BatchOptions", lambda *a, **k: real(*a, **{**k, "runner": filling_runner})
    )
    assert main(["batch", str(table), "--out", str(out), "--backend", "serial", "--quiet"]) == 1
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(
        f"fracgrasp batch: cannot write the index in {out}"
    )
    assert [r["status"] for r in index.read_index(out)] == ["pending"]  # the last whole index


@pytest.mark.parametrize(("umask", "mode"), [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)])
def test_every_output_respects_the_umask(tmp_path, umask, mode):
    table = _table(tmp_path, ["a"])
    out = tmp_path / "out"
    old = os.umask(umask)
    try:
        _run(batch.crop_jobs(table, overrides=TINY), out)
    finally:
        os.umask(old)
    files = sorted(p for p in out.rglob("*") if p.is_file())
    names = {p.relative_to(out).as_posix() for p in files}
    assert {"index.csv", "index.html", "a/a.html", "a/run.json", "a/summary.json"} <= names
    assert {p.relative_to(out).as_posix(): oct(p.stat().st_mode & 0o777) for p in files} == {
        n: oct(mode) for n in names
    }


def test_a_batch_touches_nothing_in_a_folder_another_batch_holds(tmp_path):
    import fcntl

    table = _table(tmp_path, ["a"])
    out = tmp_path / "out"
    out.mkdir()
    # another batch holds the lock and is in the middle of its own write test
    fd = os.open(out / index.LOCK_NAME, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        os.pwrite(fd, b"pid 1 on elsewhere\n", 0)
        (out / ".fracgrasp-write-test").write_text("")
        before = {p.name: p.stat().st_mtime_ns for p in out.iterdir()}
        with pytest.raises(index.BatchLockedError, match="in use by another batch"):
            _run(batch.crop_jobs(table, overrides=TINY), out)
        # the old write test ran before the lock: it replaced and removed the other's file,
        # whose own removal then failed ("--out ... cannot be used: No such file or directory")
        assert {p.name: p.stat().st_mtime_ns for p in out.iterdir()} == before
    finally:
        os.close(fd)


@pytest.mark.slow  # a batch process importing the package
def test_kill_9_before_the_first_report_finishes_still_leaves_an_index(tmp_path):
    table = _table(tmp_path, ["a", "b", "c"])
    out = tmp_path / "out"
    calls = tmp_path / "calls.txt"
    env = {"FAKE_CALLS": str(calls), "FAKE_RELEASE": str(tmp_path / "never")}
    proc = _run_in_subprocess(table, out, env)
    _wait_for(lambda: _calls(calls) == ["a"], proc)
    proc.kill()
    proc.communicate(timeout=60)
    assert [(r["crop"], r["status"]) for r in index.read_index(out)] == [
        ("a", "pending"),
        ("b", "pending"),
        ("c", "pending"),
    ]
    assert "0 of 3 report(s) ok, 3 pending" in (out / "index.html").read_text()
