"""The docs' notebook runs: ``docs/run_notebooks.py`` and :func:`fracgrasp.reports.notebooks.reproduce`
for a chosen set of notebooks.

``make docs`` (and ``make test``) executes, in one process and in warm kernels, the numbered
notebooks whose executed copy is out of date; the others keep theirs.  These tests replace the
kernel runs by a fake that writes the copy (the real runs are ``make test``'s notebook step).
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import nbformat
import pytest

from fracgrasp.core import paths
from fracgrasp.reports import notebooks


def _script():
    spec = importlib.util.spec_from_file_location(
        "run_notebooks", paths.ROOT / "docs" / "run_notebooks.py"
    )
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _notebooks(folder: Path, *names: str) -> list[Path]:
    """Notebooks named ``names`` in ``folder``, each importing one module (read for the kernel's
    imports, :func:`fracgrasp.reports.notebooks.notebooks_imports`)."""
    folder.mkdir(exist_ok=True)
    out = []
    for name in names:
        nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("import math")])
        nbformat.write(nb, str(folder / name))
        out.append(folder / name)
    return out


def _fake_warm_run(seen):
    def run(nb, out, **kwargs):
        if Path(nb).name.startswith("02_"):
            raise RuntimeError("simulated cell error")
        seen.append((Path(nb).name, kwargs["timeout"]))
        Path(out).parent.mkdir(parents=True, exist_ok=True)
        Path(out).write_text("executed")
        return out

    return run


def test_reproduce_runs_only_the_notebooks_it_is_given_with_their_cell_limit(monkeypatch, tmp_path):
    seen = []
    monkeypatch.setattr(notebooks, "numbered_notebooks", lambda: pytest.fail("every notebook"))
    monkeypatch.setattr(notebooks, "run_in_warm_kernel", _fake_warm_run(seen))
    chosen = _notebooks(tmp_path / "src", "03_c.ipynb", "01_a.ipynb")
    notebooks.reproduce(tmp_path / "out", notebooks=chosen, cell_timeout=7.0)
    assert sorted(seen) == [("01_a.ipynb", 7.0), ("03_c.ipynb", 7.0)]
    assert sorted(p.name for p in (tmp_path / "out").glob("*.ipynb")) == [
        "01_a.ipynb",
        "03_c.ipynb",
    ]


def test_the_docs_script_runs_its_notebooks_in_warm_kernels_at_the_quick_cell_limit(
    monkeypatch, tmp_path, capsys
):
    script = _script()
    seen = []
    monkeypatch.setattr(notebooks, "run_in_warm_kernel", _fake_warm_run(seen))
    chosen = _notebooks(tmp_path / "src", "01_a.ipynb")
    assert script.main([str(tmp_path / "out"), *map(str, chosen), "--workers", "1"]) == 0
    assert seen == [("01_a.ipynb", script.CELL_TIMEOUT_S)]
    assert "executed 1 notebook in" in capsys.readouterr().out


def test_the_docs_script_names_a_failing_notebook_and_fails_after_running_the_rest(
    monkeypatch, tmp_path, capsys
):
    script = _script()
    seen = []
    monkeypatch.setattr(notebooks, "run_in_warm_kernel", _fake_warm_run(seen))
    chosen = _notebooks(tmp_path / "src", "01_a.ipynb", "02_b.ipynb", "03_c.ipynb")
    status = script.main([str(tmp_path / "out"), *map(str, chosen), "--workers", "1"])
    err = capsys.readouterr().err
    assert status == 1
    assert [name for name, _ in seen] == ["01_a.ipynb", "03_c.ipynb"]
    assert (
        "1 of 3 notebooks failed" in err and "02_b.ipynb: RuntimeError: simulated cell error" in err
    )


def test_the_docs_script_with_nothing_out_of_date_runs_nothing(monkeypatch, tmp_path, capsys):
    monkeypatch.setattr(notebooks, "reproduce", lambda *a, **kw: pytest.fail("ran notebooks"))
    assert _script().main([str(tmp_path)]) == 0
    assert "up to date" in capsys.readouterr().out
