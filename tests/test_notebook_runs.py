"""fracgrasp.reports.notebooks: run_notebook and reproduce.

A hung cell fails its notebook at the cell limit (nothing is rerun); a kernel that dies while
starting is replaced; a run nobody watches tells the notebook so (``interactive = False``), and a
notebook builds live widgets only for a person (``live_widgets``), so a headless run of the
explorer opens no widget comm at all.
"""

from pathlib import Path

import nbformat
import papermill as pm
import pytest

from fracgrasp.core import paths
from fracgrasp.reports import notebooks


class _FakePapermill:
    """Stands in for papermill.execute_notebook: fails the first ``n_fail`` calls."""

    def __init__(self, n_fail: int, error: type[BaseException]):
        self.n_fail, self.error, self.calls = n_fail, error, []

    def __call__(self, source, output, **kwargs):
        self.calls.append(kwargs)
        if len(self.calls) <= self.n_fail:
            raise self.error("simulated")
        Path(output).write_text("{}")


def test_a_cell_that_times_out_fails_the_run_at_once(tmp_path, monkeypatch):
    fake = _FakePapermill(1, TimeoutError)  # nbclient's CellTimeoutError is a TimeoutError
    monkeypatch.setattr(pm, "execute_notebook", fake)
    with pytest.raises(TimeoutError):
        notebooks.run_notebook(Path("x.ipynb"), tmp_path / "x.ipynb", timeout=5.0)
    assert len(fake.calls) == 1  # not rerun: the hang it was rerun for is gone (live_widgets)
    assert fake.calls[0]["execution_timeout"] == 5.0
    assert "timeout_func" not in fake.calls[0]  # one limit for every cell


def test_cell_error_is_raised_at_once(tmp_path, monkeypatch):
    fake = _FakePapermill(1, RuntimeError)
    monkeypatch.setattr(pm, "execute_notebook", fake)
    with pytest.raises(RuntimeError):
        notebooks.run_notebook(Path("x.ipynb"), tmp_path / "x.ipynb", timeout=5.0)
    assert len(fake.calls) == 1


def test_reproduce_bounds_each_cell(monkeypatch, tmp_path):
    seen = []
    monkeypatch.setattr(notebooks, "numbered_notebooks", lambda: [Path("01_a.ipynb")])
    monkeypatch.setattr(notebooks, "run_notebook", lambda nb, out, **kw: seen.append(kw) or out)
    notebooks.reproduce(tmp_path, warm=False)
    assert seen == [{"timeout": notebooks.REPRODUCE_CELL_TIMEOUT_S}]


def test_reproduce_runs_its_notebooks_in_warm_kernels_of_all_their_imports(monkeypatch, tmp_path):
    names = [Path(n) for n in ("01_a.ipynb", "02_b.ipynb")]
    seen = []
    monkeypatch.setattr(notebooks, "numbered_notebooks", lambda: names)
    monkeypatch.setattr(notebooks, "notebooks_imports", lambda nbs: f"imports of {len(nbs)}")
    monkeypatch.setattr(notebooks, "run_notebook", lambda *a, **kw: pytest.fail("a fresh kernel"))
    monkeypatch.setattr(
        notebooks, "run_in_warm_kernel", lambda nb, out, **kw: seen.append((nb, kw)) or out
    )
    notebooks.reproduce(tmp_path)
    # by default: every notebook, in one kind of kernel, prepared with every notebook's imports
    kw = {"timeout": notebooks.REPRODUCE_CELL_TIMEOUT_S, "imports": "imports of 2"}
    assert notebooks.REPRODUCE_WARM and seen == [(names[0], kw), (names[1], kw)]


def _fake_run(nb, out, **kwargs):
    """Writes the executed copy, or fails for a notebook named 02_*: runs in the pool's processes."""
    if Path(nb).name.startswith("02_"):
        raise RuntimeError("simulated cell error")
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    Path(out).write_text(str(kwargs["timeout"]))
    return out


def test_parallel_reproduce_runs_every_notebook_and_names_the_failure(monkeypatch, tmp_path):
    names = [Path(n) for n in ("01_a.ipynb", "02_b.ipynb", "03_c.ipynb")]
    monkeypatch.setattr(notebooks, "numbered_notebooks", lambda: names)
    monkeypatch.setattr(notebooks, "run_notebook", _fake_run)  # forked workers inherit it
    with pytest.raises(notebooks.ReproduceFailed, match="1 of 3 notebooks failed:\n  02_b.ipynb: "):
        notebooks.reproduce(tmp_path, workers=2, warm=False)
    # the notebooks beside the failing one still finished
    assert (tmp_path / "01_a.ipynb").read_text() == str(notebooks.REPRODUCE_CELL_TIMEOUT_S)
    assert (tmp_path / "03_c.ipynb").exists()


def test_serial_reproduce_runs_every_notebook_prints_each_failure_once_then_names_them(
    monkeypatch, tmp_path, capsys
):
    names = [Path(n) for n in ("01_a.ipynb", "02_b.ipynb", "03_c.ipynb")]
    monkeypatch.setattr(notebooks, "numbered_notebooks", lambda: names)
    monkeypatch.setattr(notebooks, "run_notebook", _fake_run)
    with pytest.raises(notebooks.ReproduceFailed) as failed:
        notebooks.reproduce(tmp_path, warm=False)
    out, err = capsys.readouterr()
    assert (tmp_path / "03_c.ipynb").exists()  # a failure does not stop the notebooks after it
    assert err.count("simulated cell error") == 1 and "FAILED 02_b.ipynb after" in err
    # one line as each starts and as each ends, in order
    assert [ln.split()[0] for ln in out.splitlines()][:3] == ["running", "01_a.ipynb", "running"]
    assert (
        str(failed.value)
        == "1 of 3 notebooks failed:\n  02_b.ipynb: RuntimeError: simulated cell error"
    )


@pytest.mark.notebook
def test_a_failed_cell_is_told_in_one_line_with_the_line_that_raised(tmp_path):
    # the assert on line 12: IPython's arrow narrows as the line number widens ("---> 12")
    padding = "".join(f"y{k} = {k}\n" for k in range(9))
    cell = (
        padding
        + "limit = 5\nvalue = 2\nassert value > limit, f'value {value} is {limit - value} below {limit}'"
    )
    nb = nbformat.v4.new_notebook()
    nb.metadata["kernelspec"] = {
        "name": "python3",
        "display_name": "Python 3",
        "language": "python",
    }
    nb.cells = [nbformat.v4.new_code_cell("x = 1"), nbformat.v4.new_code_cell(cell)]
    nbformat.write(nb, tmp_path / "01_a.ipynb")
    with pytest.raises(pm.PapermillExecutionError) as exc:
        notebooks.run_notebook(tmp_path / "01_a.ipynb", tmp_path / "out.ipynb")
    e = exc.value
    line = "assert value > limit, f'value {value} is {limit - value} below {limit}'"
    assert notebooks.failure_in_words(e) == (
        f"AssertionError in cell [2]: value 2 is 3 below 5 (at: {line})"
    )
    # a bare assert has no message: the line that raised (from the same traceback) says what failed
    bare = pm.PapermillExecutionError(
        e.cell_index, e.exec_count, e.source, e.ename, "", e.traceback
    )
    assert notebooks.failure_in_words(bare) == f"AssertionError in cell [2]: {line}"


def test_reproduce_refuses_no_workers():
    with pytest.raises(ValueError, match="workers"):
        notebooks.reproduce(workers=0)


def test_run_order_starts_the_longest_recorded_notebook_first(tmp_path):
    names = [Path(n) for n in ("01_a.ipynb", "02_b.ipynb", "03_c.ipynb", "04_d.ipynb")]
    (tmp_path / notebooks.DURATIONS_FILE).write_text('{"02_b": 5.0, "03_c": 60.0, "01_a": 1.0}')
    order = [nb.name for nb in notebooks.run_order(names, tmp_path)]
    # recorded times decide; the unrecorded 04_d counts as 0 s and ties keep reading order
    assert order == ["03_c.ipynb", "02_b.ipynb", "01_a.ipynb", "04_d.ipynb"]


def test_run_order_without_a_record_starts_the_known_long_notebooks(tmp_path):
    names = notebooks.numbered_notebooks()
    order = [nb.stem for nb in notebooks.run_order(names, tmp_path / "none")]
    longest = max(notebooks.EXPECTED_SECONDS, key=notebooks.EXPECTED_SECONDS.get)
    assert order[0] == longest
    assert sorted(order) == sorted(nb.stem for nb in names)  # only the order changes
    unknown = [s for s in order if s not in notebooks.EXPECTED_SECONDS]
    assert unknown == sorted(unknown)  # no notebook jumps the queue for its cells' tags


def test_parallel_reproduce_records_each_notebooks_seconds_and_keeps_a_failed_ones_old(
    monkeypatch, tmp_path
):
    names = [Path(n) for n in ("01_a.ipynb", "02_b.ipynb", "03_c.ipynb")]
    (tmp_path / notebooks.DURATIONS_FILE).write_text('{"02_b": 42.0}')
    monkeypatch.setattr(notebooks, "numbered_notebooks", lambda: names)
    monkeypatch.setattr(notebooks, "run_notebook", _fake_run)
    with pytest.raises(notebooks.ReproduceFailed, match="02_b.ipynb: RuntimeError: simulated"):
        notebooks.reproduce(tmp_path, workers=2, warm=False)
    import json

    rec = json.loads((tmp_path / notebooks.DURATIONS_FILE).read_text())
    assert rec["02_b"] == 42.0  # the failed notebook keeps its last good time
    assert set(rec) == {"01_a", "02_b", "03_c"} and 0 <= rec["01_a"] < 30


def _notebook(path: Path, parameters: str | None) -> Path:
    """A one-cell notebook, its cell tagged ``parameters`` when ``parameters`` is given."""
    nb = nbformat.v4.new_notebook()
    nb.metadata["kernelspec"] = {
        "name": "python3",
        "display_name": "Python 3",
        "language": "python",
    }
    cell = nbformat.v4.new_code_cell(parameters or "x = 1")
    if parameters is not None:
        cell.metadata["tags"] = ["parameters"]
    nb.cells = [cell]
    nbformat.write(nb, path)
    return path


def test_a_run_tells_a_notebook_that_declares_interactive_that_nobody_watches(
    tmp_path, monkeypatch
):
    fake = _FakePapermill(0, RuntimeError)
    monkeypatch.setattr(pm, "execute_notebook", fake)
    explorer = _notebook(tmp_path / "e.ipynb", 'crop = "tomato"\ninteractive = None')
    report = _notebook(tmp_path / "r.ipynb", 'crop = "tomato"')
    plain = _notebook(tmp_path / "p.ipynb", None)
    notebooks.run_notebook(explorer, tmp_path / "o1.ipynb", {"crop": "kiwifruit"})
    notebooks.run_notebook(explorer, tmp_path / "o2.ipynb", {"interactive": True})
    notebooks.run_notebook(report, tmp_path / "o3.ipynb", {"crop": "kiwifruit"})
    notebooks.run_notebook(plain, tmp_path / "o4.ipynb")
    given = [c["parameters"] for c in fake.calls]
    assert given[0] == {"interactive": False, "crop": "kiwifruit"}
    assert given[1] == {"interactive": True}  # the caller's value wins
    # a notebook without the parameter gets none (papermill would warn of an unknown one)
    assert given[2] == {"crop": "kiwifruit"} and given[3] == {}
    assert notebooks.HEADLESS_PARAMETERS == {"interactive": False}


def test_live_widgets_follows_the_parameter_else_asks_for_a_jupyter_server(monkeypatch):
    monkeypatch.delenv("JPY_SESSION_NAME", raising=False)
    assert notebooks.live_widgets(None) is False  # papermill, nbmake, nbconvert
    assert notebooks.live_widgets(True) is True
    monkeypatch.setenv("JPY_SESSION_NAME", "/notebooks/08_explore.ipynb")  # what JupyterLab sets
    assert notebooks.live_widgets(None) is True
    assert notebooks.live_widgets(False) is False  # a run that says so stays headless


@pytest.mark.notebook
@pytest.mark.parametrize(
    "parameters",
    [
        # both runs execute notebook 08 whole: the default tier keeps the one nbmake's run takes
        pytest.param(None, id="run_notebook", marks=pytest.mark.slow),
        pytest.param({"interactive": None}, id="default_as_nbmake_runs_it"),
    ],
)
def test_the_explorer_run_headless_opens_no_widget_comm_and_shows_its_figure(
    parameters, tmp_path, monkeypatch
):
    # The hang came from nbclient's stand-in for the Output widget writing on the shell socket
    # while the client waited there for the cell's reply (jupyter/nbclient#312): with no widget
    # comm, nothing is written.  Every comm message the kernel sends is counted.
    import nbclient.client

    comms = []
    spied = nbclient.client.NotebookClient.handle_comm_msg

    def spy(self, outs, msg, cell_index):
        comms.append(msg["msg_type"])
        return spied(self, outs, msg, cell_index)

    monkeypatch.setattr(nbclient.client.NotebookClient, "handle_comm_msg", spy)
    monkeypatch.delenv("JPY_SESSION_NAME", raising=False)
    monkeypatch.setenv("FRACGRASP_QUICK", "1")
    source = paths.NOTEBOOKS / "08_explore.ipynb"
    out = notebooks.run_notebook(source, tmp_path / "08.ipynb", parameters, timeout=120.0)
    nb = nbformat.read(out, as_version=4)
    assert comms == []
    assert "widgets" not in nb.metadata  # nbclient stores the state of every widget it saw
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    mimes = {m for o in outputs for m in o.get("data", {})}
    assert "application/vnd.jupyter.widget-view+json" not in mimes
    figures = [o for o in outputs if "image/png" in o.get("data", {})]
    assert len(figures) == 1  # the explorer's figure at the crop's values, not a text "VBox(...)"
    assert not any("VBox(" in str(o.get("data", {}).get("text/plain", "")) for o in outputs)


class _DeadKernel:
    """papermill.execute_notebook whose kernel dies at start for the first ``n`` calls."""

    def __init__(self, n: int):
        self.n, self.calls = n, 0

    def __call__(self, source, output, **kwargs):
        self.calls += 1
        if self.calls <= self.n:
            raise RuntimeError(notebooks.KERNEL_START_FAILURE)
        Path(output).write_text("{}")


def test_a_kernel_that_dies_while_starting_is_replaced(tmp_path, monkeypatch):
    fake = _DeadKernel(1)
    monkeypatch.setattr(pm, "execute_notebook", fake)
    out = notebooks.run_notebook(Path("x.ipynb"), tmp_path / "x.ipynb", timeout=5.0)
    assert out.read_text() == "{}" and fake.calls == 2


def test_a_kernel_that_never_starts_is_reported_after_the_allowed_restarts(tmp_path, monkeypatch):
    fake = _DeadKernel(99)
    monkeypatch.setattr(pm, "execute_notebook", fake)
    with pytest.raises(RuntimeError, match="kernel_info"):
        notebooks.run_notebook(Path("x.ipynb"), tmp_path / "x.ipynb", timeout=5.0)
    assert fake.calls == notebooks.KERNEL_START_RETRIES + 1


def test_the_reproduce_command_says_each_failure_once_and_exits_1(monkeypatch, tmp_path, capsys):
    from fracgrasp.__main__ import main

    names = [Path(n) for n in ("01_a.ipynb", "02_b.ipynb")]
    monkeypatch.setattr(notebooks, "numbered_notebooks", lambda: names)
    monkeypatch.setattr(notebooks, "run_notebook", _fake_run)
    monkeypatch.setattr(notebooks.paths, "BUILD", tmp_path)
    monkeypatch.setattr(notebooks, "REPRODUCE_WARM", False)  # fresh kernels: _fake_run
    assert main(["reproduce", "--workers", "1"]) == 1
    err = capsys.readouterr().err
    # the failure as it happened, then the summary naming it: no traceback
    assert err.count("simulated cell error") == 2 and "Traceback" not in err
    assert err.splitlines()[-2:] == [
        "fracgrasp reproduce: 1 of 2 notebooks failed:",
        "  02_b.ipynb: RuntimeError: simulated cell error",
    ]
