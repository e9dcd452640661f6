"""tools/structure.py: each measure on small synthetic packages (so it can fail), then on fracgrasp.

The tool runs in this process (:func:`_run` calls its ``main``, as its ``__main__`` block does),
one test runs it as a command; the whole of fracgrasp is measured in the slow tier, since
``make lint-structure`` (``make test``'s lint step) checks the real tree with the same tool.
"""

from __future__ import annotations

import contextlib
import importlib.util
import io
import subprocess
import sys
import textwrap
from dataclasses import dataclass
from pathlib import Path

import pytest

from fracgrasp.core import paths

TOOL = paths.ROOT / "tools" / "structure.py"


def _load_tool():
    spec = importlib.util.spec_from_file_location("structure_tool", TOOL)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # dataclasses look their module up by name
    spec.loader.exec_module(mod)
    return mod


S = _load_tool()


def _package(tmp_path: Path, files: dict[str, str], name: str = "pkg") -> Path:
    root = tmp_path / name
    root.mkdir(parents=True)
    (root / "__init__.py").write_text('"""A package."""\n')
    for rel, text in files.items():
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        init = path.parent / "__init__.py"
        if not init.exists():
            init.write_text('"""A floor."""\n')
        path.write_text(textwrap.dedent(text))
    return root


FLOORS = ("--floors", "low,high")


@dataclass(frozen=True)
class Run:
    """What a run of the tool gave: its exit status and what it printed."""

    returncode: int
    stdout: str
    stderr: str


def _run(package: Path, *args: str) -> Run:
    """``python tools/structure.py package *args``, in this process (the tool imports nothing)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = S.main([str(package), *args])
    return Run(code, out.getvalue(), err.getvalue())


def _command(package: Path, *args: str) -> subprocess.CompletedProcess:
    """The tool as ``make lint-structure`` runs it: a command whose exit status is the verdict."""
    return subprocess.run(
        [sys.executable, str(TOOL), str(package), *args], capture_output=True, text=True
    )


def _function(name: str, n_code: int, docstring_lines: int = 0, comments: int = 0) -> str:
    """A function with exactly ``n_code`` lines of code (the def line included)."""
    body = [f"def {name}(x):"]
    if docstring_lines:
        body += ['    """Doc.'] + ["    more"] * (docstring_lines - 2) + ['    """']
    for i in range(n_code - 2):
        body.append(f"    x = x + {i}")
        if i < comments:
            body += ["    # a comment", ""]
    body.append("    return x")
    return "\n".join(body) + "\n"


# --- the checks, one by one ----------------------------------------------------------------


def test_a_clean_package_passes_with_status_0(tmp_path):
    pkg = _package(
        tmp_path,
        {"low/a.py": _function("f", 10), "high/b.py": "from ..low.a import f\n", "__main__.py": ""},
    )
    res = _run(pkg, *FLOORS)
    assert res.returncode == 0, res.stdout
    assert "structure: ok" in res.stdout


def test_the_command_exits_with_the_verdict_and_prints_what_main_prints(tmp_path):
    up = _package(tmp_path, {"low/a.py": "from ..high.b import g\n", "high/b.py": "g = 1\n"})
    res = _command(up, *FLOORS)  # one process: each run costs an interpreter's start
    assert res.returncode == 1 and "structure: FAIL" in res.stdout
    assert res.stdout == _run(up, *FLOORS).stdout


def test_a_module_outside_a_subpackage_fails(tmp_path):
    pkg = _package(tmp_path, {"low/a.py": "x = 1\n", "loose.py": "x = 1\n"})
    res = _run(pkg, *FLOORS)
    assert res.returncode == 1 and "modules outside a subpackage: 1" in res.stdout
    assert "pkg.loose" in res.stdout


def test_an_import_up_the_floors_fails_even_under_type_checking_or_by_name(tmp_path):
    for i, text in enumerate(
        [
            "from ..high.b import g\n",
            "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from ..high.b import g\n",
            "import importlib\nb = importlib.import_module('pkg.high.b')\n",
        ]
    ):
        pkg = _package(tmp_path / str(i), {"low/a.py": text, "high/b.py": "g = 1\n"})
        res = _run(pkg, *FLOORS)
        assert res.returncode == 1, text
        assert "pkg.low.a:" in res.stdout and "(high is above low)" in res.stdout


def test_a_subpackage_that_is_no_floor_fails(tmp_path):
    pkg = _package(tmp_path, {"low/a.py": "x = 1\n", "attic/b.py": "x = 1\n"})
    res = _run(pkg, *FLOORS)
    assert res.returncode == 1 and "subpackage 'attic' is not a floor" in res.stdout


def test_a_lazy_import_of_a_package_module_fails_a_third_party_one_does_not(tmp_path):
    ok = _package(tmp_path, {"low/a.py": "def f():\n    import json\n    return json\n"}, name="ok")
    assert _run(ok, *FLOORS).returncode == 0
    lazy = _package(
        tmp_path,
        {"low/a.py": "x = 1\n", "high/b.py": "def f():\n    from ..low import a\n    return a\n"},
        name="lazy",
    )
    res = _run(lazy, *FLOORS)
    assert res.returncode == 1 and "lazy.high.b:2: lazy.low.a" in res.stdout


def test_a_function_with_more_than_seven_parameters_fails(tmp_path):
    seven = "def f(a, b, /, c, d=1, *args, e, f=2, g, **kw):\n    return a\n"
    ok = _package(tmp_path, {"low/a.py": seven}, name="ok")
    assert _run(ok, *FLOORS).returncode == 0  # *args, **kw are not counted
    method = "class C:\n    def m(self, a, b, c, d, e, f, g):\n        return a\n"
    assert _run(_package(tmp_path, {"low/a.py": method}, name="meth"), *FLOORS).returncode == 0
    eight = "def f(a, b, c, d, *, e, f, g, h):\n    return a\n"
    wide = _package(tmp_path, {"low/a.py": "x = 1\n", "high/b.py": eight}, name="wide")
    res = _run(wide, *FLOORS)
    assert res.returncode == 1, res.stdout
    assert "functions with more than 7 parameters (group them in a dataclass): 1" in res.stdout
    assert "wide.high.b.f (line 1): 8" in res.stdout


def test_function_length_counts_code_not_docstrings_comments_or_blanks():
    src = _function("f", 60, docstring_lines=30, comments=20)
    assert S.function_sizes("m", src)[0].code_lines == 60


def test_sizes_are_reported_without_limits(tmp_path):
    pkg = _package(tmp_path, {"low/a.py": "x = 1\n" * 2000 + _function("f", 300)})
    res = _run(pkg, *FLOORS)
    assert res.returncode == 0, res.stdout
    assert "pkg.low.a: 2300" in res.stdout and "pkg.low.a.f (line 2001): 300" in res.stdout


def test_methods_and_nested_functions_are_measured_by_their_dotted_name():
    src = textwrap.dedent(
        """
        class C:
            def m(self):
                def inner():
                    return 1
                return inner()
        """
    )
    sizes = {f.name: f.code_lines for f in S.function_sizes("m", src)}
    assert sizes == {"C.m": 4, "C.m.inner": 2}


def test_a_multiline_string_that_is_not_a_docstring_is_code():
    src = 'def f():\n    x = 1\n    s = """a\nb\nc"""\n    return s\n'
    assert S.function_sizes("m", src)[0].code_lines == 6


def test_a_cycle_inside_a_floor_is_found(tmp_path):
    pkg = _package(
        tmp_path,
        {
            "low/crops.py": "from .harvest import plan\n",
            "low/harvest.py": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from .crops import plan\n",
        },
    )
    st = S.measure(pkg)
    assert st.cycles == [["pkg.low.crops", "pkg.low.harvest"]]
    res = _run(pkg, *FLOORS)
    assert res.returncode == 1 and "pkg.low.crops <-> pkg.low.harvest" in res.stdout


def test_longer_cycles_and_absolute_imports_are_found(tmp_path):
    pkg = _package(
        tmp_path,
        {
            "low/a.py": "import pkg.low.b\n",
            "low/b.py": "from pkg.low import c\n",
            "low/c.py": "from . import a as first\n",
            "low/d.py": "from .a import *\n",  # into the cycle, not part of it
        },
    )
    assert S.measure(pkg).cycles == [["pkg.low.a", "pkg.low.b", "pkg.low.c"]]


def test_private_names_taken_from_another_module_fail(tmp_path):
    pkg = _package(
        tmp_path,
        {
            "low/a.py": "_helper = 1\n__version__ = '1'\n",
            "low/b.py": "from .a import _helper, __version__\n",
            "low/c.py": "from . import a as mod\n\ndef f():\n    return mod._helper\n",
        },
    )
    st = S.measure(pkg)
    found = sorted((m, text) for m, _, text in st.private_imports)
    assert found == [
        ("pkg.low.b", "from pkg.low.a import _helper"),
        ("pkg.low.c", "pkg.low.a._helper"),
    ]
    res = _run(pkg, *FLOORS)
    assert res.returncode == 1 and "pkg.low.b:1: from pkg.low.a import _helper" in res.stdout


def test_a_folder_without_init_is_status_2(tmp_path):
    res = _run(tmp_path)
    assert res.returncode == 2 and "__init__.py" in res.stderr


# --- fracgrasp itself ----------------------------------------------------------------------


@pytest.mark.slow
def test_measures_of_fracgrasp_agree_with_an_independent_count():
    root = paths.ROOT / "fracgrasp"
    st = S.measure(root)
    files = sorted(root.rglob("*.py"))
    assert len(st.module_lines) == len(files)
    for f in files:
        with open(f, encoding="utf-8") as fh:  # what wc -l counts (every file ends in a newline)
            n = sum(1 for _ in fh)
        parts = list(f.relative_to(root.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        assert st.module_lines[".".join(parts)] == n, f


def test_every_subpackage_of_fracgrasp_is_a_floor_and_says_what_it_may_import():
    root = paths.ROOT / "fracgrasp"
    found = {p.parent.name for p in root.glob("*/__init__.py")}
    assert found == set(S.FLOORS)
    for name in S.FLOORS:
        doc = (root / name / "__init__.py").read_text()
        assert "import" in doc, name  # the two lines: what it holds, what it may import


@pytest.mark.slow  # make lint-structure checks the real tree in make test's lint step
def test_fracgrasp_meets_the_structure_rules():
    res = _run(paths.ROOT / "fracgrasp")
    assert res.returncode == 0, res.stdout
