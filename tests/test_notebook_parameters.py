"""Every numbered notebook's ``parameters`` cell is one papermill can read (issue 21 §2).

papermill infers a notebook's parameters line by line (``papermill --help-notebook``): a line with
a second ``=`` (in its comment, say) is skipped with "Unable to parse line", and a value split over
lines around a comment is read wrong, so that parameter is missing or has a broken default.
"""

from __future__ import annotations

import ast
import json
import logging

import papermill as pm
import pytest

from fracgrasp.reports.notebooks import numbered_notebooks


def _parameters_source(notebook) -> str | None:
    cells = json.loads(notebook.read_text())["cells"]
    tagged = [c for c in cells if "parameters" in c.get("metadata", {}).get("tags", [])]
    return "".join(tagged[0]["source"]) if tagged else None


WITH_PARAMETERS = [nb for nb in numbered_notebooks() if _parameters_source(nb) is not None]


def test_most_notebooks_have_a_parameters_cell():
    assert len(WITH_PARAMETERS) >= 8, [nb.name for nb in WITH_PARAMETERS]


@pytest.mark.parametrize("notebook", WITH_PARAMETERS, ids=lambda p: p.stem)
def test_papermill_infers_every_parameter_with_its_default(notebook, caplog):
    source = _parameters_source(notebook)
    assert source is not None
    assigned = {
        t.id: node.value
        for node in ast.parse(source).body
        if isinstance(node, ast.Assign)
        for t in node.targets
        if isinstance(t, ast.Name)
    }
    with caplog.at_level(logging.WARNING, logger="papermill"):
        inferred = pm.inspect_notebook(str(notebook))
    assert [r.getMessage() for r in caplog.records if "Unable to parse" in r.getMessage()] == []
    assert list(inferred) == list(assigned)
    for name, value in assigned.items():
        try:
            literal = ast.literal_eval(value)
        except ValueError:  # a call such as work_size(200, 12): papermill keeps its text
            continue
        assert ast.literal_eval(inferred[name]["default"]) == literal, name
