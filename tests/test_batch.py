"""Crop batches: papermill injects parameters, failures are recorded, re-runs skip, backends agree.

Each report costs a kernel start, so the batch runs once per module (a tiny
three-crop table, one row deliberately bad, tiny Q maps) and the tests read
what it left behind.  The bad row is refused by the batch's own validation
without a kernel.  Faults (crashes, locks, truncated files) are tested without
kernels in ``test_batch_faults.py``.
"""

from __future__ import annotations

import json
import math
import os
import shutil
from html.parser import HTMLParser

import nbformat
import pytest

from fracgrasp.__main__ import main
from fracgrasp.reports import batch, index, notebooks, plots, sweeps

TABLE = """\
# three crops for the batch tests; 'bad' has a negative stem radius on purpose
crop_name,stem_radius_mm,stem_radius_mm_src,youngs_modulus_MPa,youngs_modulus_MPa_src,notes
tomato,1.5,paper Table 1,700,paper Table 1,
thick_tomato,2.0,test value,900,test value,
bad,-1.0,test value,700,test value,deliberately bad
"""

TINY = {"map_positions": 3, "map_orientations": 3, "n_sides": 8}


@pytest.fixture(scope="module")
def table(tmp_path_factory):
    path = tmp_path_factory.mktemp("table") / "crops.csv"
    path.write_text(TABLE)
    return path


@pytest.fixture(scope="module")
def code():
    # Pinned for the module: other people edit the package while these tests run.
    return batch.code_fingerprint()


@pytest.fixture(scope="module")
def local_run(table, code, tmp_path_factory):
    out = tmp_path_factory.mktemp("local")
    jobs = batch.crop_jobs(table, overrides=TINY)
    # A caller's MPLBACKEND=Agg reaches the kernels; reports must still get their figures
    # (test_reports_open_offline_with_figures_inline counts them).
    saved = os.environ.get("MPLBACKEND")
    os.environ["MPLBACKEND"] = "Agg"
    try:
        results = batch.run_batch(
            jobs, out, batch.BatchOptions("local", workers=2, code=code, progress=False)
        )
    finally:
        if saved is None:
            os.environ.pop("MPLBACKEND")
        else:
            os.environ["MPLBACKEND"] = saved
    return out, jobs, results


@pytest.mark.slow
def test_batch_completes_with_two_reports_and_one_clear_failure(local_run):
    out, _, results = local_run
    rows = index.read_index(out)
    assert [r["crop"] for r in rows] == ["tomato", "thick_tomato", "bad"]
    assert [r["status"] for r in rows] == ["ok", "ok", "failed"]
    bad = rows[2]
    assert (
        bad["error"]
        == "CropParameterError: crops.csv line 5 (bad): stem_radius_mm must be positive, got -1.0"
    )
    for row in rows[:2]:
        assert row["error"] == ""
        assert (out / row["report"]).is_file()
    assert bad["report"] == ""
    html = (out / "index.html").read_text()
    assert 'href="thick_tomato/thick_tomato.html"' in html
    assert "stem_radius_mm must be positive" in html
    assert {r.name: r.skipped for r in results} == {
        "tomato": False,
        "thick_tomato": False,
        "bad": False,
    }


@pytest.mark.slow
def test_papermill_injects_parameters_and_the_report_holds_them(local_run):
    out, _, _ = local_run
    summary = json.loads((out / "thick_tomato" / "summary.json").read_text())
    assert summary["status"] == "ok"
    assert summary["parameters"]["stem_radius_mm"] == 2.0
    assert summary["parameters"]["youngs_modulus_MPa"] == 900.0
    assert summary["parameters"]["map_positions"] == 3
    res = summary["results"]
    # The report computed eq. (9) with the injected radius: a brittle circle in pure
    # bending fails at M_b = S_u pi c^3 / 4 (modified Mohr), here inside Δ.
    c = summary["parameters"]["stem_radius_mm"] * 1e-3
    assert res["failure_mode"] == "bending"
    assert res["eq9_M_b_Nm"] == pytest.approx(30e6 * math.pi * c**3 / 4, rel=1e-9)
    assert res["Q"] > 0 and res["strategy"] in ("bend", "twist", "bend+twist")
    assert res["squeeze_N"] > 0
    thin = json.loads((out / "tomato" / "summary.json").read_text())["results"]
    assert thin["eq9_M_b_Nm"] == pytest.approx(res["eq9_M_b_Nm"] * (1.5 / 2.0) ** 3, rel=1e-9)
    nb = nbformat.read(out / "thick_tomato" / "thick_tomato.ipynb", as_version=4)
    injected = [c for c in nb.cells if "injected-parameters" in c.metadata.get("tags", [])]
    assert len(injected) == 1 and "stem_radius_mm = 2.0" in injected[0].source
    report = (out / "thick_tomato" / "thick_tomato.html").read_text()
    assert "Harvest report: thick_tomato" in report
    assert "validate_parameters(" not in report  # code cells are hidden
    # every input is listed with its source from the table's _src column
    assert "<td>youngs_modulus_MPa</td>" in report and "<td>test value</td>" in report
    assert "paper Table 1" in (out / "tomato" / "tomato.html").read_text()
    assert "template-note" not in report and "Crop report template" not in report


class _Resources(HTMLParser):
    """Every URL a page would fetch on opening: script/img/iframe src, link href, CSS url()."""

    def __init__(self):
        super().__init__()
        self.urls: list[str] = []
        self.scripts = 0

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if tag == "script":
            self.scripts += 1
        if tag in ("script", "img", "iframe", "embed", "source", "audio", "video") and attrs.get(
            "src"
        ):
            self.urls.append(attrs["src"])
        if tag == "link" and attrs.get("href"):
            self.urls.append(attrs["href"])


def _fetched_urls(page: str) -> list[str]:
    import re

    parser = _Resources()
    parser.feed(page)
    css = re.findall(r"url\(\s*['\"]?([^'\")]+)", page) + re.findall(
        r"@import\s+['\"]([^'\"]+)", page
    )
    return [u for u in parser.urls + css if not u.startswith("data:")]


@pytest.mark.slow
def test_reports_open_offline_with_figures_inline(local_run):
    out, _, _ = local_run
    for name in ("thick_tomato", "tomato"):
        page = (out / name / f"{name}.html").read_text()
        assert _fetched_urls(page) == [], (
            name
        )  # no CDN require.js / MathJax / mermaid, nothing external
        assert "cdnjs" not in page and "unpkg" not in page
    page = (out / "thick_tomato" / "thick_tomato.html").read_text()
    # the four figures (failure envelope, friction, Q map, GWS) are PNG data URIs
    assert page.count('src="data:image/png;base64,') == 4
    # the parser does see external resources when a page has them
    assert _fetched_urls(
        '<script src="https://cdn.example/x.js"></script><link href="//f/s.css">'
    ) == ["https://cdn.example/x.js", "//f/s.css"]


@pytest.mark.slow
def test_bad_row_is_refused_before_its_kernel_starts(local_run):
    out, _, results = local_run
    bad = next(r for r in results if r.name == "bad")
    assert bad.status == "failed" and bad.report is None and bad.seconds == 0.0
    assert not (out / "bad").exists()  # no folder, no kernel: the batch validated it first


@pytest.mark.slow
def test_unknown_papermill_name_stops_the_report_at_the_top_in_words(tmp_path, code):
    # papermill only warns about a -p name the template lacks; the report must refuse it.
    job = batch.ReportJob("typo", {**TINY, "crop_name": "typo", "bruise_limit": 5.0})
    res = batch.execute_job(job, tmp_path, batch.REPORT_TEMPLATE, code)
    assert res.status == "failed"
    assert "unknown parameter 'bruise_limit' (did you mean 'bruise_limit_N'?)" in res.error
    summary = json.loads((tmp_path / "typo" / "summary.json").read_text())
    assert summary["status"] == "failed" and summary["stage"] == "parameters"
    report = (tmp_path / "typo" / "typo.html").read_text()
    assert (
        "did you mean &#x27;bruise_limit_N&#x27;?" in report
        or "did you mean 'bruise_limit_N'?" in report
    )
    assert "Harvest report" not in report  # nothing after the failed check ran
    assert "The failure task" not in report  # the sections it never reached are left out
    assert "papermill encountered an exception" not in report  # banner pointing at hidden code
    assert _fetched_urls(report) == []  # a stopped report opens offline too
    # and the batch refuses the same job up front, without a kernel
    (refused,) = batch.run_batch(
        [job], tmp_path / "b", batch.BatchOptions("serial", code=code, progress=False)
    )
    assert refused.status == "failed" and "did you mean 'bruise_limit_N'?" in refused.error


@pytest.mark.slow
def test_rerun_with_nothing_changed_does_no_work(local_run, code):
    out, jobs, _ = local_run
    before = {p: p.stat().st_mtime_ns for p in out.rglob("*") if p.is_file() and p.parent != out}
    index_before = index.read_index(out)
    results = batch.run_batch(
        jobs, out, batch.BatchOptions("local", workers=2, code=code, progress=False)
    )
    assert [r.skipped for r in results] == [True, True, False]  # 'bad' is refused up front again
    after = {p: p.stat().st_mtime_ns for p in out.rglob("*") if p.is_file() and p.parent != out}
    assert after == before
    assert index.read_index(out) == index_before


@pytest.mark.slow
def test_a_changed_row_or_code_reruns_only_what_changed(local_run, code, table, tmp_path):
    out, jobs, _ = local_run
    out = shutil.copytree(out, tmp_path / "out")  # a copy: the other tests read the run unchanged
    changed = [
        j
        if j.name != "tomato"
        else batch.ReportJob(j.name, {**j.parameters, "bruise_limit_N": 12.0}, j.origin)
        for j in jobs
    ]
    results = batch.run_batch(changed, out, batch.BatchOptions("serial", code=code, progress=False))
    assert {r.name: r.skipped for r in results} == {
        "tomato": False,
        "thick_tomato": True,
        "bad": False,  # refused again by the up-front validation (no kernel, no folder)
    }
    summary = json.loads((out / "tomato" / "summary.json").read_text())
    assert summary["parameters"]["bruise_limit_N"] == 12.0
    # A code change changes every fingerprint (without running anything here).
    assert all(
        batch.job_fingerprint(j, batch.REPORT_TEMPLATE, code)
        != batch.job_fingerprint(j, batch.REPORT_TEMPLATE, code + "x")
        for j in jobs
    )


@pytest.mark.slow
def test_dask_and_local_give_the_same_index(local_run, table, code, tmp_path):
    from distributed import LocalCluster

    out, _, _ = local_run
    jobs = batch.crop_jobs(table, overrides=TINY)
    dask_out = tmp_path / "dask"
    # An existing cluster given by its address, as `--scheduler tcp://host:port` does.
    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None
    ) as cluster:
        results = batch.run_batch(
            jobs,
            dask_out,
            batch.BatchOptions(
                "dask", scheduler=cluster.scheduler_address, code=code, progress=False
            ),
        )
    assert not any(r.skipped for r in results)
    assert index.read_index(dask_out) == index.read_index(out)
    assert (dask_out / "index.csv").read_text() == (out / "index.csv").read_text()


@pytest.mark.slow
def test_cli_batch_on_its_own_local_cluster(local_run, table, capsys):
    out, _, _ = local_run
    argv = ["batch", str(table), "--out", str(out), "--threads", "--workers", "1"]
    for k, v in TINY.items():
        argv += ["--set", f"{k}={v}"]
    assert main(argv) == 1  # the bad row fails, so the command says so
    printed = capsys.readouterr().out
    assert "via dask (1 local worker(s))" in printed and "1 failed (bad)" in printed
    assert [r["status"] for r in index.read_index(out)] == ["ok", "ok", "failed"]


# -- machinery without kernels -------------------------------------------------------


def test_fingerprint_ignores_bookkeeping_and_sees_parameters_logs_and_code(tmp_path):
    job = batch.ReportJob("a", {"stem_radius_mm": 1.0})
    fp = batch.job_fingerprint(job, batch.REPORT_TEMPLATE, "c")
    moved = batch.ReportJob(
        "a", {"stem_radius_mm": 1.0, "summary_path": "/elsewhere", "origin": "x"}
    )
    assert batch.job_fingerprint(moved, batch.REPORT_TEMPLATE, "c") == fp
    assert (
        batch.job_fingerprint(
            batch.ReportJob("a", {"stem_radius_mm": 1.1}), batch.REPORT_TEMPLATE, "c"
        )
        != fp
    )
    log = tmp_path / "rig.csv"
    log.write_text("1")
    with_log = batch.ReportJob("a", {"friction_log": str(log)})
    fp_log = batch.job_fingerprint(with_log, batch.REPORT_TEMPLATE, "c")
    log.write_text("2")
    assert batch.job_fingerprint(with_log, batch.REPORT_TEMPLATE, "c") != fp_log
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "m.py").write_text("x = 1\n")
    first = batch.code_fingerprint([pkg], extra=[])
    assert batch.code_fingerprint([pkg], extra=[]) == first
    (pkg / "m.py").write_text("x = 2\n")
    assert batch.code_fingerprint([pkg], extra=[]) != first


def test_sweep_jobs_cover_the_grid_with_labels():
    base = batch.ReportJob("tomato", {"friction_scale": 1.0, "max_twist_deg": 40.0}, origin="t")
    grid = sweeps.parse_grid(["friction_scale=0.8,1.0,1.2", "max_twist_deg=20,40"])
    assert grid == {"friction_scale": [0.8, 1.0, 1.2], "max_twist_deg": [20, 40]}
    jobs = sweeps.sweep_jobs(base, grid)
    assert len(jobs) == 6
    assert {(j.parameters["friction_scale"], j.parameters["max_twist_deg"]) for j in jobs} == {
        (f, t) for f in (0.8, 1.0, 1.2) for t in (20, 40)
    }
    assert len({j.slug for j in jobs}) == 6
    assert all(
        j.label
        == {
            "friction_scale": j.parameters["friction_scale"],
            "max_twist_deg": j.parameters["max_twist_deg"],
        }
        for j in jobs
    )
    with pytest.raises(ValueError, match="unknown parameter"):
        sweeps.sweep_jobs(base, {"friction": [1]})
    # a swept value is no longer the table's: its source and estimate mark follow the grid
    sourced = batch.ReportJob(
        "t",
        {
            "max_twist_deg": 40.0,
            "estimated": ["max_twist_deg", "bruise_limit_N"],
            "sources": {"max_twist_deg": "estimate: x", "bruise_limit_N": "estimate: y"},
        },
    )
    (job,) = sweeps.sweep_jobs(sourced, {"max_twist_deg": [60]})
    assert job.parameters["estimated"] == ["bruise_limit_N"]
    assert job.parameters["sources"] == {
        "max_twist_deg": "sweep grid value",
        "bruise_limit_N": "estimate: y",
    }


def _result(name, q, strategy, label, status="ok"):
    summary = {"status": status, "results": {"Q": q, "strategy": strategy, "task_feasible": True}}
    return index.JobResult(
        name,
        status,
        None if status == "ok" else "E: boom <b>",
        summary,
        None,
        "f",
        False,
        0.0,
        label,
    )


def test_index_and_sweep_plot_from_results(tmp_path):
    grid = {"friction_scale": [0.8, 1.2], "max_twist_deg": [20, 40]}
    results = [
        _result("t__a", 0.5, "bend", {"friction_scale": 0.8, "max_twist_deg": 20}),
        _result("t__b", 1.5, "twist", {"friction_scale": 1.2, "max_twist_deg": 20}),
        _result("t__c", math.nan, "twist", {"friction_scale": 0.8, "max_twist_deg": 40}),
        _result("t__d", None, None, {"friction_scale": 1.2, "max_twist_deg": 40}, status="failed"),
    ]
    index.write_index(results, tmp_path)
    rows = index.read_index(tmp_path)
    assert [r["friction_scale"] for r in rows] == ["0.8", "1.2", "0.8", "1.2"]
    assert rows[3]["status"] == "failed" and rows[3]["error"] == "E: boom <b>"
    assert "E: boom &lt;b&gt;" in (tmp_path / "index.html").read_text()
    png = plots.plot_sweep(results, grid, tmp_path / "sweep.png")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_swept_result_column_appears_once_in_the_index(tmp_path):
    results = [
        _result("t__a", 0.5, "bend", {"bruise_limit_N": 10.0}),
        _result("t__b", None, None, {"bruise_limit_N": 20.0}, status="failed"),
    ]
    index.write_index(results, tmp_path)
    header = (tmp_path / "index.csv").read_text().splitlines()[0].split(",")
    assert header.count("bruise_limit_N") == 1
    assert [r["bruise_limit_N"] for r in index.read_index(tmp_path)][1] == "20.0"


def test_cli_rejects_a_broken_table(tmp_path, capsys):
    path = tmp_path / "crops.csv"
    path.write_text(
        "crop_name,stem_radius,stem_radius_src\na,1,x\n"
    )  # a missing _src fails a row only
    assert main(["batch", str(path), "--out", str(tmp_path / "o"), "--backend", "serial"]) == 2
    assert "unknown column 'stem_radius'" in capsys.readouterr().err


@pytest.mark.slow
def test_sweep_runs_the_grid_and_plots_the_recommendation(table, code, tmp_path):
    (base,) = batch.crop_jobs(table, ["tomato"], overrides=TINY)
    grid = {"max_twist_deg": [40, 60]}
    results = sweeps.run_sweep(
        base, grid, tmp_path, batch.BatchOptions("local", workers=2, code=code, progress=False)
    )
    rows = index.read_index(tmp_path)
    assert [r["max_twist_deg"] for r in rows] == ["40", "60"]
    assert all(r["status"] == "ok" for r in rows), [(r["crop"], r["error"]) for r in rows]
    # Θ = 40° leaves only bending (pure torsion needs more twist than Θ allows); 60° lets twisting compete.
    by_theta = {  # the paper's strategies (the pulls are scored beside them, issue 18)
        r.label["max_twist_deg"]: {
            k
            for k in r.summary["results"]["ratios_by_strategy"]
            if k in ("bend", "twist", "bend+twist")
        }
        for r in results
    }
    assert set(by_theta[40]) == {"bend"} and set(by_theta[60]) == {"bend", "twist"}
    assert (tmp_path / "sweep.png").read_bytes()[:4] == b"\x89PNG"
    assert 'src="sweep.png"' in (tmp_path / "index.html").read_text()


@pytest.mark.slow
def test_run_notebook_is_quiet_but_still_fails_on_errors(tmp_path, capfd):
    # One kernel, no TCP-encryption warning on the terminal; a failing cell still raises.
    from papermill.exceptions import PapermillExecutionError

    nb = nbformat.v4.new_notebook()
    nb.metadata["kernelspec"] = {
        "name": "python3",
        "display_name": "Python 3",
        "language": "python",
    }
    params = nbformat.v4.new_code_cell("x = 1")
    params.metadata["tags"] = ["parameters"]
    nb.cells = [params, nbformat.v4.new_code_cell("assert x == 1, f'x is {x}'")]
    src = tmp_path / "tiny.ipynb"
    nbformat.write(nb, src)
    with pytest.raises(PapermillExecutionError, match="x is 2"):
        notebooks.run_notebook(src, tmp_path / "out.ipynb", {"x": 2})
    captured = capfd.readouterr()
    assert "without encryption" not in captured.err + captured.out


def test_report_warnings_are_listed_in_the_index(tmp_path):
    res = index.JobResult(
        "t",
        "ok",
        None,
        {"status": "ok", "results": {"Q": 2.0}, "warnings": ["rig log: ratio <b>5</b>", "w2"]},
        "t/t.html",
        "f",
        False,
        0.0,
    )
    index.write_index([res], tmp_path)
    (row,) = index.read_index(tmp_path)
    assert row["warnings"] == "rig log: ratio <b>5</b> | w2"
    page = (tmp_path / "index.html").read_text()
    assert "<li>rig log: ratio &lt;b&gt;5&lt;/b&gt;</li><li>w2</li>" in page
