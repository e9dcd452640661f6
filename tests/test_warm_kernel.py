"""Warm kernels (fracgrasp.reports.notebooks): a kernel kept from notebook to notebook gives each
the state of a fresh kernel, is dropped after a failed run, and no kernel is shut down by SIGINT.

The kernels' tests start real kernels (a few seconds each), so they are slow; the state's save
and restore and the template's imports are tested in this process.
"""

from __future__ import annotations

import asyncio
import json
import os
import re
import sys
import time
import warnings

import nbformat
import psutil
import pytest

from fracgrasp.core import paths
from fracgrasp.reports import notebooks

# A notebook that shows the state a cell starts in, then changes all of it (a report that
# leaves a mess); its second run in a warm kernel must show what its run in a fresh one shows.
LOOK = """\
shell = get_ipython()
print("names:", sorted(k for k in globals() if not k.startswith("_") and k not in ("In", "Out", "exit", "quit", "open", "get_ipython", "shell")))
print("count:", shell.execution_count, "xmode:", shell.InteractiveTB.mode)
print("cwd:", os.getcwd() == str(notebooks_folder), "env:", os.environ.get("FRACGRASP_TEST_DIRT"))
print("rc:", plt.rcParams["lines.linewidth"], "figures:", plt.get_fignums(), "np:", np.geterr()["divide"])
print("path:", sys.path[-1] == "/dirt", "filters:", len(warnings.filters))
for _ in range(2):  # the "default" action: once per place
    warnings.warn("shown once by a fresh kernel", UserWarning)
"""
DIRT = """\
dirt = 1
os.environ["FRACGRASP_TEST_DIRT"] = "left"
os.chdir("/")
plt.rcParams["lines.linewidth"] = 7.0
plt.figure()
np.seterr(divide="ignore")
get_ipython().InteractiveTB.set_mode("Minimal")
sys.path.append("/dirt")
warnings.simplefilter("ignore")
"""


def _notebook(path, cells, parameters="fail = False\nnotebooks_folder = ''"):
    nb = nbformat.v4.new_notebook()
    nb.metadata["kernelspec"] = {
        "name": "python3",
        "display_name": "Python 3",
        "language": "python",
    }
    first = nbformat.v4.new_code_cell(parameters)
    first.metadata["tags"] = ["parameters"]
    head = "import os\nimport sys\nimport warnings\n\nimport matplotlib.pyplot as plt\nimport numpy as np"
    nb.cells = [first, nbformat.v4.new_code_cell(head)] + [
        nbformat.v4.new_code_cell(c) for c in cells
    ]
    nbformat.write(nb, path)
    return path


def _outputs(path):
    """Each code cell's execution count and outputs; a cell's file is named by the kernel's pid."""
    nb = json.loads(path.read_text())
    return [
        (
            c.get("execution_count"),
            [
                (
                    o["output_type"],
                    o.get("name"),
                    re.sub(r"ipykernel_\d+", "ipykernel_N", "".join(o.get("text", ""))),
                )
                for o in c["outputs"]
            ],
        )
        for c in nb["cells"]
        if c["cell_type"] == "code"
    ]


@pytest.mark.slow
def test_a_warm_kernel_gives_each_notebook_the_state_of_a_fresh_kernel(tmp_path):
    nb = _notebook(tmp_path / "look.ipynb", [LOOK, DIRT])
    params = {"notebooks_folder": str(paths.NOTEBOOKS)}
    fresh = notebooks.run_notebook(nb, tmp_path / "fresh.ipynb", params)
    try:
        first = notebooks.run_in_warm_kernel(nb, tmp_path / "warm1.ipynb", params)
        second = notebooks.run_in_warm_kernel(nb, tmp_path / "warm2.ipynb", params)
    finally:
        notebooks.close_warm_kernels()
    look = _outputs(fresh)
    printed = "".join(t for _, kind, t in look[3][1] if kind == "stdout")
    # the fresh kernel's view: nothing left over, the warning shown (once), the cell counted from 1
    assert "names: ['fail', 'notebooks_folder', 'np', 'os', 'plt', 'sys', 'warnings']" in printed
    assert [count for count, _ in look] == [1, 2, 3, 4, 5] and "cwd: True env: None" in printed
    assert "figures: [] np: warn" in printed and "path: False" in printed
    assert [
        t.count("UserWarning: shown once") for _, kind, t in look[3][1] if kind == "stderr"
    ] == [1]
    # the warm kernel shows the same before and after a notebook that changed all of it
    assert _outputs(first) == look
    assert _outputs(second) == look


@pytest.mark.slow
def test_a_failed_run_drops_its_kernel_and_the_next_run_gets_a_fresh_one(tmp_path):
    import papermill as pm

    nb = _notebook(
        tmp_path / "pid.ipynb",
        ["print(os.getpid())", "assert not fail, 'asked to fail'"],
    )

    def pid(name, fail=False):
        out = notebooks.run_in_warm_kernel(nb, tmp_path / name, {"fail": fail})
        return int(_outputs(out)[3][1][0][2])

    try:
        a = pid("a.ipynb")
        assert pid("b.ipynb") == a  # the same kernel ran both
        with pytest.raises(pm.PapermillExecutionError, match="asked to fail"):
            notebooks.run_in_warm_kernel(nb, tmp_path / "c.ipynb", {"fail": True})
        assert _outputs(tmp_path / "c.ipynb")[3][1][0][2].strip() == str(a)  # it failed there
        assert not psutil.pid_exists(a) or psutil.Process(a).status() == psutil.STATUS_ZOMBIE
        assert pid("d.ipynb") != a
    finally:
        notebooks.close_warm_kernels()


def _shutdown_while_busy(manager_class):
    """Start a kernel, shut it down while a cell sleeps; the names of the errors it reported."""

    async def run():
        km = manager_class(kernel_name="python3")
        await km.start_kernel(extra_arguments=list(notebooks.KERNEL_ARGUMENTS))
        kc = km.client()
        kc.start_channels()
        await kc.wait_for_ready(timeout=60)
        msg_id = kc.execute("import time\nprint('started', flush=True)\ntime.sleep(60)")
        seen: list[dict] = []
        while not any(m["msg_type"] == "stream" for m in seen):
            msg = await kc.get_iopub_msg(timeout=60)
            if msg["parent_header"].get("msg_id") == msg_id:
                seen.append(msg)
        t0 = time.perf_counter()
        await km.shutdown_kernel()
        took = time.perf_counter() - t0
        while True:
            try:
                seen.append(await kc.get_iopub_msg(timeout=1))
            except Exception:  # queue.Empty: nothing more
                break
        kc.stop_channels()
        errors = [m["content"]["ename"] for m in seen if m["msg_type"] == "error"]
        return errors, took, await km.is_alive()

    return asyncio.run(run())


@pytest.mark.slow
def test_kernels_are_shut_down_without_sigint():
    from jupyter_client.manager import AsyncKernelManager

    # jupyter_client's own manager interrupts first: the sleeping cell gets a KeyboardInterrupt
    # (an idle kernel ignores it; one still in a handler logs "KeyboardInterrupt caught in kernel.")
    errors, _, alive = _shutdown_while_busy(AsyncKernelManager)
    assert errors == ["KeyboardInterrupt"] and not alive
    errors, took, alive = _shutdown_while_busy(notebooks.quiet_kernel_manager())
    assert errors == [] and not alive
    assert took < 30  # ended by SIGTERM after the shutdown wait, not after the cell's 60 s


# -- in this process -------------------------------------------------------------


def test_template_imports_are_the_top_level_imports_of_every_code_cell_once(tmp_path):
    nb = nbformat.v4.new_notebook()
    nb.cells = [
        nbformat.v4.new_markdown_cell("import nothing"),
        nbformat.v4.new_code_cell("x = 1  # parameters"),
        nbformat.v4.new_code_cell("import math\nfrom os import path as p\ny = math.pi"),
        nbformat.v4.new_code_cell("%matplotlib inline\nimport json"),  # not Python: skipped
        nbformat.v4.new_code_cell("def f():\n    import csv\nimport math\nimport fracgrasp.core"),
    ]
    nbformat.write(nb, tmp_path / "t.ipynb")
    assert notebooks.template_imports(tmp_path / "t.ipynb") == (
        "import math\nfrom os import path as p\nimport fracgrasp.core"
    )
    # the report template's own: everything its cells use, nothing else
    lines = notebooks.template_imports(notebooks.paths.NOTEBOOKS / "07_crop_report.ipynb")
    assert "from fracgrasp.harvest import plan as harvest" in lines.splitlines()
    assert all(ln.startswith(("import ", "from ")) for ln in lines.splitlines())


def test_restore_puts_back_what_save_saw(tmp_path, monkeypatch):
    import matplotlib
    import numpy as np

    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("FRACGRASP_TEST_KEPT", "kept")
    saved_path, saved_filters = list(sys.path), list(warnings.filters)
    saved_err, width = np.geterr(), matplotlib.rcParams["lines.linewidth"]
    notebooks.save_kernel_state()
    try:
        os.chdir("/")
        os.environ["FRACGRASP_TEST_DIRT"] = "left"
        os.environ["FRACGRASP_TEST_KEPT"] = "changed"
        sys.path.append("/dirt")
        warnings.simplefilter("ignore")
        np.seterr(all="ignore")
        matplotlib.rcParams["lines.linewidth"] = width + 3
        notebooks.restore_kernel_state()
        assert os.getcwd() == str(tmp_path)
        assert "FRACGRASP_TEST_DIRT" not in os.environ
        assert os.environ["FRACGRASP_TEST_KEPT"] == "kept"
        assert sys.path == saved_path and list(warnings.filters) == saved_filters
        assert np.geterr() == saved_err and matplotlib.rcParams["lines.linewidth"] == width
    finally:
        sys.path[:] = saved_path
        warnings.filters[:] = saved_filters
        np.seterr(**saved_err)
        matplotlib.rcParams["lines.linewidth"] = width


# reproduce's warm kernel: other notebooks one after another in the kernel of all their imports
SEEDS = """\
np.random.seed(0)
random.seed(0)
np.set_printoptions(precision=2)
os.environ["FRACGRASP_QUICK"] = "changed"
os.environ["FRACGRASP_TEST_DIRT"] = "left"
plt.style.use("ggplot")
plt.figure()
plt.ioff()
print(size, os.getpid())
"""
SEES = """\
print("numpy seeded:", np.random.rand() == 0.5488135039273248)  # np.random.seed(0)'s first
print("random seeded:", random.random() == 0.8444218515250481)  # random.seed(0)'s first
print("print options:", np.get_printoptions()["precision"])
print("env:", os.environ.get("FRACGRASP_QUICK"), os.environ.get("FRACGRASP_TEST_DIRT"))
print("pyplot:", plt.rcParams["axes.facecolor"], plt.get_fignums(), plt.isinteractive())
print("parameter:", "size" in globals())
print("main:", sorted(k for k in globals() if len(k) > 4 and k[:2] == k[-2:] == "__"), __spec__)  # spawn reads __spec__
"""


def _plain_notebook(path, cells, parameters=None):
    nb = nbformat.v4.new_notebook()
    nb.metadata["kernelspec"] = {
        "name": "python3",
        "display_name": "Python 3",
        "language": "python",
    }
    head = nbformat.v4.new_code_cell(
        "import os\nimport random\n\nimport matplotlib.pyplot as plt\nimport numpy as np"
    )
    nb.cells = [head] + [nbformat.v4.new_code_cell(c) for c in cells]
    if parameters is not None:
        first = nbformat.v4.new_code_cell(parameters)
        first.metadata["tags"] = ["parameters"]
        nb.cells.insert(0, first)
    nbformat.write(nb, path)
    return path


@pytest.mark.slow
def test_reproduces_warm_kernel_gives_the_next_notebook_a_fresh_state(tmp_path, monkeypatch):
    monkeypatch.setenv("FRACGRASP_QUICK", "1")  # what the kernels inherit
    seeds = _plain_notebook(tmp_path / "seeds.ipynb", [SEEDS], parameters="size = 1")
    sees = _plain_notebook(tmp_path / "sees.ipynb", [SEES])
    imports = notebooks.notebooks_imports([seeds, sees])
    assert imports.splitlines() == [
        "import os",
        "import random",
        "import matplotlib.pyplot as plt",
        "import numpy as np",
    ]
    fresh = notebooks.run_notebook(sees, tmp_path / "fresh.ipynb")
    try:
        warm = []
        for i, nb in enumerate([seeds, sees, seeds, sees]):
            params = {"size": 9} if nb == seeds else None
            out = tmp_path / f"warm{i}.ipynb"
            warm.append(notebooks.run_in_warm_kernel(nb, out, params, imports=imports))
    finally:
        notebooks.close_warm_kernels()
    look = _outputs(fresh)
    printed = "".join(t for _, kind, t in look[-1][1] if kind == "stdout")
    # a fresh kernel: unseeded generators, default options, the inherited environment, no figure
    assert "numpy seeded: False\nrandom seeded: False\nprint options: 8\n" in printed
    assert "'__name__', '__package__', '__spec__'] None\n" in printed  # as ipykernel sets them
    assert "env: 1 None\n" in printed and "pyplot: white [] True\nparameter: False" in printed
    size, pid = _outputs(warm[0])[-1][1][0][2].split()
    assert size == "9"  # the parameter reached the notebook that declares it
    assert _outputs(warm[2])[-1][1][0][2].split() == ["9", pid]  # one kernel ran all four
    for out in warm[1::2]:
        assert _outputs(out) == look
