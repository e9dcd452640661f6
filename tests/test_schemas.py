"""core.schema: the safe YAML reader (bounds, lines), pydantic errors in words, plausibility ranges."""

import warnings

import pytest
from pydantic import BaseModel, ConfigDict

from fracgrasp.core import schema


def _write(tmp_path, text: str, name: str = "f.yaml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_lines_are_those_of_the_keys_and_items(tmp_path):
    p = _write(
        tmp_path,
        "# a comment\nname: x\nlimits:\n  a: 1\n  b: [1, 2]\nitems:\n  - {k: 1}\n  - {k: 2}\n",
    )
    doc = schema.load_yaml(p)
    assert doc.data == {"name": "x", "limits": {"a": 1, "b": [1, 2]}, "items": [{"k": 1}, {"k": 2}]}
    assert doc.line(("name",)) == 2 and doc.line(("limits", "a")) == 4
    assert doc.line(("limits", "b")) == 5 and doc.line(("items", 1, "k")) == 8
    assert doc.line(("limits", "missing")) == 3  # a missing key: the line of its mapping


def test_a_file_read_again_is_a_fresh_copy_and_an_edited_one_is_read_anew(tmp_path):
    """load_yaml parses a text once a process: a caller's change to its document is not the
    next caller's, and a file edited since (other text, same name) gives its new values."""
    p = _write(tmp_path, "limits:\n  a: 1\n  b: [1, 2]\n")
    first = schema.load_yaml(p)
    first.data["limits"]["b"].append(3)
    first.lines.clear()
    again = schema.load_yaml(p)
    assert again.data == {"limits": {"a": 1, "b": [1, 2]}} and again.line(("limits", "b")) == 3
    p.write_text("limits:\n\n  a: 2\n")
    edited = schema.load_yaml(p)
    assert edited.data == {"limits": {"a": 2}} and edited.line(("limits", "a")) == 3
    twice = _write(tmp_path, "a: 1\na: 2\n", "twice.yaml")
    for _ in range(2):  # an error is no result to keep: it is raised on every read
        with pytest.raises(schema.SchemaFileError, match="given twice"):
            schema.load_yaml(twice)


def test_expansion_beyond_the_node_cap_is_refused(tmp_path):
    """24 aliases (under MAX_ALIASES) that would expand to 512,000 values (over MAX_NODES)."""
    base = "[" + ", ".join(["1"] * 1000) + "]"
    text = f"a0: &a0 {base}\n" + "".join(
        f"a{k}: &a{k} [" + ", ".join([f"*a{k - 1}"] * 8) + "]\n" for k in (1, 2, 3)
    )
    assert text.count("*") <= schema.MAX_ALIASES and 1000 * 8**3 > schema.MAX_NODES
    with pytest.raises(schema.SchemaFileError, match="billion laughs"):
        schema.load_yaml(_write(tmp_path, text))


def test_a_few_aliases_are_read(tmp_path):
    doc = schema.load_yaml(_write(tmp_path, "a: &v [1, 2]\nb: *v\n"))
    assert doc.data == {"a": [1, 2], "b": [1, 2]} and doc.data["a"] is not doc.data["b"]


@pytest.mark.parametrize(
    "text, line, words",
    [
        ("a: 1\nb:\n  c: 2\n  c: 3\n", 4, "given twice"),
        ("a: 1\nb: !!python/object/apply:os.system ['true']\n", 2, "not plain data"),
        ("base: &b {x: 1}\nc:\n  <<: *b\n", 3, "merge keys"),
        ("a: [1, 2\nb: 3\n", 2, "not valid YAML"),
        (
            "a: 1\n" + "b: " + "[" * (schema.MAX_DEPTH + 2) + "]" * (schema.MAX_DEPTH + 2) + "\n",
            2,
            "deeper",
        ),
    ],
)
def test_what_is_not_a_small_plain_file_is_refused_with_its_line(tmp_path, text, line, words):
    with pytest.raises(schema.SchemaFileError, match=words) as info:
        schema.load_yaml(_write(tmp_path, text))
    assert info.value.line == line


def test_did_you_mean_names_the_closest_key_only_when_close():
    assert (
        schema.did_you_mean("neighbors", ["neighbours", "obstacles"])
        == " (did you mean 'neighbours'?)"
    )
    assert schema.did_you_mean("zzz", ["neighbours", "obstacles"]) == ""


class _Inner(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)
    stroke_m: float


class _Outer(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)
    name: str
    limits: _Inner


def test_validate_document_names_field_and_line_of_every_problem(tmp_path):
    p = _write(tmp_path, "name: 3\nlimits:\n  strok_m: 1\n")
    with pytest.raises(schema.SchemaFileError) as info:
        schema.validate_document(_Outer, schema.load_yaml(p))
    e = info.value
    # the unknown key first (it explains the missing one), then the others, each with its line
    assert (e.field, e.line) == ("limits.strok_m", 3) and "did you mean 'stroke_m'" in str(e)
    assert "field 'name' (line 1)" in str(e) and "field 'limits.stroke_m' (line 2): missing" in str(
        e
    )


def test_check_ranges_errors_outside_hard_and_warns_outside_soft(tmp_path):
    ranges = {("limits", "stroke_m"): schema.Range((None, 1.0), (0.005, 0.3), "m", "in m")}
    ok = schema.load_yaml(_write(tmp_path, "limits: {stroke_m: 0.085}\n", "ok.yaml"))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        schema.check_ranges(ok, ranges, "a gripper")
    odd = schema.load_yaml(_write(tmp_path, "limits: {stroke_m: 0.5}\n", "odd.yaml"))
    with pytest.warns(
        schema.FilePlausibilityWarning, match=r"odd\.yaml: field 'limits\.stroke_m' \(line 1\)"
    ):
        schema.check_ranges(odd, ranges, "a gripper")
    bad = schema.load_yaml(_write(tmp_path, "limits: {stroke_m: 85}\n", "bad.yaml"))
    with pytest.raises(schema.SchemaFileError, match="above 1 m") as info:
        schema.check_ranges(bad, ranges, "a gripper")
    assert info.value.line == 1 and info.value.field == "limits.stroke_m"
