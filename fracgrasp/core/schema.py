"""Input files read by a schema: a safe YAML reader with line numbers, pydantic errors in words.

Gripper files (:mod:`fracgrasp.robots.grippers`) and scene files (:mod:`fracgrasp.scene.plant`)
are small hand-written YAML files.  :func:`load_yaml` reads one so that nothing in it can
hang or swamp the reader, and remembers the line of every key and list item:

* a path that is not a file (a folder), a file above :data:`MAX_FILE_BYTES`, text that is
  not UTF-8 (the line of the first bad byte), a key given twice, a tag that is not plain
  data (``!!python/object``), more than :data:`MAX_ALIASES` aliases, more than
  :data:`MAX_NODES` values once the aliases are expanded (a "billion laughs" file) or a
  nesting deeper than :data:`MAX_DEPTH` is a :class:`SchemaFileError` naming the file and
  the line, raised before any expansion;
* :func:`validate_document` checks the data against a pydantic model (unknown keys refused,
  with a "did you mean" from :func:`did_you_mean`) and turns its errors into one
  :class:`SchemaFileError` that names the file, the line and the field of each;
* :func:`check_ranges` checks the numbers that have a physical unit: outside what can be
  physically right is an error, outside what is usual a :class:`FilePlausibilityWarning`.

Examples
--------
>>> did_you_mean("neighbors", ["name", "neighbours", "obstacles"])
" (did you mean 'neighbours'?)"
>>> field_name(("added_frames", 0, "xyz"))
'added_frames[0].xyz'
"""

from __future__ import annotations

import copy
import difflib
import functools
import math
import warnings
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Union, get_args, get_origin

import pydantic
import yaml

from .validation import PlausibilityWarning

__all__ = [
    "MAX_FILE_BYTES",
    "MAX_ALIASES",
    "MAX_NODES",
    "MAX_DEPTH",
    "SchemaFileError",
    "FilePlausibilityWarning",
    "YamlDocument",
    "Range",
    "did_you_mean",
    "field_name",
    "read_text_file",
    "load_yaml",
    "validate_document",
    "check_ranges",
]

MAX_FILE_BYTES: int = 1_000_000
"""Largest input file read (1 MB): the shipped gripper and scene files are a few kB."""

MAX_ALIASES: int = 32
"""Most YAML aliases (``*name``) a file may use; the shipped files use none."""

MAX_NODES: int = 100_000
"""Most values (scalars, lists, mappings) a file may hold once its aliases are expanded."""

MAX_DEPTH: int = 64
"""Deepest nesting of lists and mappings a file may have."""


class SchemaFileError(ValueError):
    """An input file that cannot be read as its schema says: names the file, the line and the field.

    Attributes
    ----------
    file : str
    field : str
        Dotted path of the key (``limits.stroke_m``, ``neighbours[0].radius_mm``);
        ``<file>`` or ``<yaml>`` when the file itself cannot be read.
    line : int or None
        1-based line in the file, when known.
    reason : str
        The message without the file, field and line.
    """

    def __init__(self, file, field: str, message: str, line: int | None = None):
        if isinstance(file, tuple):  # (file, 'section.') from a nested mapping
            file, prefix = file
            field = prefix + field
        self.file = str(file)
        self.field = field
        self.line = line
        self.reason = message
        where = f" (line {line})" if line is not None else ""
        super().__init__(f"{self.file}: field {field!r}{where}: {message}")


class FilePlausibilityWarning(PlausibilityWarning):
    """A value of an input file that parses but is outside what is usual (a unit mixed up?)."""


def did_you_mean(name: str, known: Iterable[str]) -> str:
    """``" (did you mean 'x'?)"`` for the closest of ``known`` (difflib, cutoff 0.6), else ``""``."""
    close = difflib.get_close_matches(str(name), [str(k) for k in known], n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


def field_name(path: Sequence) -> str:
    """A data path as a person reads it: keys joined by dots, list positions in brackets."""
    out = ""
    for part in path:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out or "<top>"


def read_text_file(path: Path, what: str = "file", max_bytes: int = MAX_FILE_BYTES) -> str:
    """The UTF-8 text of ``path``; a folder, a missing, huge or non-UTF-8 file is a :class:`SchemaFileError`.

    A UTF-8 byte-order mark is dropped.  The size is checked before anything is read.
    """
    path = Path(path)
    if path.is_dir():
        raise SchemaFileError(path, "<file>", f"is a folder, not a {what}")
    try:
        size = path.stat().st_size
    except OSError as exc:
        raise SchemaFileError(path, "<file>", f"cannot be read: {exc.strerror or exc}") from None
    if size > max_bytes:
        raise SchemaFileError(
            path,
            "<file>",
            f"is {size:,} bytes, above the {max_bytes:,} a {what} may have; is it the right file?",
        )
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise SchemaFileError(path, "<file>", f"cannot be read: {exc.strerror or exc}") from None
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        raise SchemaFileError(
            path,
            "<file>",
            f"not UTF-8 text (byte 0x{data[exc.start]:02x} on line {line}); save the file as UTF-8",
            line,
        ) from None


@dataclass
class YamlDocument:
    """A YAML file read by :func:`load_yaml`: its data and the line of every key and list item.

    Attributes
    ----------
    file : str
    data : object
        Plain Python data (dict, list, str, int, float, bool, None).
    lines : dict
        Data path (tuple of keys and list positions) -> 1-based line.
    """

    file: str
    data: Any
    lines: dict = field(default_factory=dict)

    def line(self, path: Sequence) -> int | None:
        """The line of ``path``, or of its nearest enclosing key or item that has one."""
        path = tuple(path)
        if not path:
            return self.lines.get(())
        while path:
            if path in self.lines:
                return self.lines[path]
            path = path[:-1]
        return None


class _Builder:
    """Turn a composed YAML node tree into plain data, counting aliases and expanded nodes."""

    def __init__(self, file: str):
        self.file = file
        self.lines: dict = {}
        self.nodes = 0
        self.scalars = yaml.constructor.SafeConstructor()

    def error(self, node, message: str, path=()) -> SchemaFileError:
        return SchemaFileError(
            self.file, field_name(path) if path else "<yaml>", message, node.start_mark.line + 1
        )

    def build(self, node, path: tuple, depth: int):
        self.nodes += 1
        if self.nodes > MAX_NODES:
            raise self.error(
                node,
                f"holds more than {MAX_NODES:,} values once its aliases are expanded "
                "(a 'billion laughs' file?)",
                path,
            )
        if depth > MAX_DEPTH:
            raise self.error(node, f"nests deeper than {MAX_DEPTH} levels", path)
        self.lines.setdefault(path, node.start_mark.line + 1)
        if isinstance(node, yaml.ScalarNode):
            try:
                return self.scalars.construct_object(node)
            except yaml.MarkedYAMLError as exc:
                raise self.error(node, f"not plain data: {exc.problem}", path) from None
        if isinstance(node, yaml.SequenceNode):
            if node.tag not in ("tag:yaml.org,2002:seq",):
                raise self.error(node, f"tag {node.tag!r} is not plain data", path)
            return [self.build(item, path + (k,), depth + 1) for k, item in enumerate(node.value)]
        if node.tag != "tag:yaml.org,2002:map":
            raise self.error(node, f"tag {node.tag!r} is not plain data", path)
        out: dict = {}
        for key_node, value_node in node.value:
            if (
                not isinstance(key_node, yaml.ScalarNode)
                or key_node.tag == "tag:yaml.org,2002:merge"
            ):
                raise self.error(key_node, "keys must be plain names (no merge keys '<<')", path)
            try:
                key = self.scalars.construct_object(key_node)
            except yaml.MarkedYAMLError as exc:
                raise self.error(key_node, f"key is not plain data: {exc.problem}", path) from None
            if isinstance(key, bool) or not isinstance(key, (str, int, float)):
                raise self.error(key_node, f"key {key!r} is not a name (quote it)", path)
            if key in out:
                first = self.lines.get(path + (key,))
                raise self.error(
                    key_node, f"key {key!r} is given twice (first on line {first})", path + (key,)
                )
            self.lines[path + (key,)] = key_node.start_mark.line + 1
            out[key] = self.build(value_node, path + (key,), depth + 1)
        return out


def _count_aliases(text: str, file: str) -> None:
    """Refuse more than :data:`MAX_ALIASES` aliases, from the event stream (nothing is expanded)."""
    n = 0
    for event in yaml.parse(text, Loader=yaml.SafeLoader):
        if isinstance(event, yaml.AliasEvent):
            n += 1
            if n > MAX_ALIASES:
                raise SchemaFileError(
                    file,
                    "<yaml>",
                    f"uses more than {MAX_ALIASES} aliases (*name); write the values out",
                    event.start_mark.line + 1,
                )


def load_yaml(path, what: str = "file", max_bytes: int = MAX_FILE_BYTES) -> YamlDocument:
    """Read a YAML file safely (see the module's docstring) into a :class:`YamlDocument`.

    Raises :class:`SchemaFileError` naming the file and the line for anything that is not a
    small, plain YAML file.
    """
    text = read_text_file(Path(path), what, max_bytes)
    file = str(path)
    data, lines = _parsed(text, file)
    # a copy each call: a caller that changes its document changes no other caller's
    return YamlDocument(file, copy.deepcopy(data), dict(lines))


@functools.lru_cache(maxsize=32)
def _parsed(text: str, file: str) -> tuple[Any, dict]:
    """The data and lines of ``text`` (the file ``file``), parsed once per process for the same
    text: a crop's plan reads its gripper file several times (the pure-Python parser: ~7 ms)."""
    try:
        _count_aliases(text, file)
        node = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark is not None else None
        problem = " ".join(str(x) for x in (exc.context, exc.problem) if x)
        raise SchemaFileError(file, "<yaml>", f"not valid YAML: {problem}", line) from None
    except yaml.YAMLError as exc:
        raise SchemaFileError(file, "<yaml>", f"not valid YAML: {exc}") from None
    except RecursionError:
        raise SchemaFileError(file, "<yaml>", f"nests deeper than {MAX_DEPTH} levels") from None
    if node is None:
        return None, {}
    builder = _Builder(file)
    return builder.build(node, (), 0), builder.lines


# -- pydantic errors in words ---------------------------------------------------------


def _models_in(annotation) -> list:
    if isinstance(annotation, type) and issubclass(annotation, pydantic.BaseModel):
        return [annotation]
    out = []
    for arg in get_args(annotation):
        out.extend(_models_in(arg))
    return out


def _tag_of(model) -> tuple:
    f = model.model_fields.get("kind")
    if f is None:
        return ()
    args = get_args(f.annotation) if get_origin(f.annotation) is not Union else ()
    return tuple(str(a) for a in args)


def _known_keys(model, loc: Sequence) -> list[str]:
    """The keys a mapping at ``loc`` (a pydantic error location) may have."""
    models = [model]
    for part in loc:
        if isinstance(part, int) or not models:
            continue
        fields = [m.model_fields[part] for m in models if part in m.model_fields]
        if fields:
            models = [m for f in fields for m in _models_in(f.annotation)]
            continue
        tagged = [m for m in models if part in _tag_of(m)]
        models = tagged or models
    return sorted({k for m in models for k in m.model_fields})


def _data_path(data, loc: Sequence) -> tuple:
    """A pydantic location as a path in the data: union tags dropped, a missing key kept last."""
    path: list = []
    here = data
    for k, part in enumerate(loc):
        if isinstance(here, list) and isinstance(part, int) and 0 <= part < len(here):
            path.append(part)
            here = here[part]
        elif isinstance(here, dict) and part in here:
            path.append(part)
            here = here[part]
        elif isinstance(here, dict) and k < len(loc) - 1:
            continue  # a union's tag ('leaf', 'function-after[...]'): not a key of the file
        else:
            path.append(part)
            break
    return tuple(path)


def _short(value) -> str:
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def _message(error: Mapping, model, loc: Sequence) -> str:
    kind = error["type"]
    if kind == "extra_forbidden":
        known = _known_keys(model, loc[:-1])
        return f"unknown key {loc[-1]!r}{did_you_mean(str(loc[-1]), known)}; known keys: {known}"
    if kind in ("missing", "union_tag_not_found"):
        return "missing"
    if kind == "union_tag_invalid":
        ctx = error.get("ctx", {})
        return f"expected one of {ctx.get('expected_tags')}, got {ctx.get('tag')!r}"
    text = str(error["msg"]).replace("Input should be", "expected").replace("Value error, ", "")
    return f"{text}, got {_short(error.get('input'))}"


def validate_document(model, doc: YamlDocument, error=SchemaFileError):
    """``model`` (a pydantic model class) validated from ``doc.data``; errors raise ``error``.

    ``error`` is :class:`SchemaFileError` or a subclass, built as ``error(file, field,
    message, line)`` with the first problem's field and line (unknown keys first); the
    message lists every problem found (each with its field and line).
    """
    if not isinstance(doc.data, dict):
        raise error(doc.file, "<top>", f"expected a mapping of keys, got {_short(doc.data)}", 1)
    try:
        return model.model_validate(doc.data)
    except pydantic.ValidationError as exc:
        problems = []
        # an unknown key first: a typo also makes the key it meant "missing"
        for e in sorted(exc.errors(), key=lambda e: e["type"] != "extra_forbidden"):
            loc = tuple(e["loc"])
            if e["type"] in ("union_tag_invalid", "union_tag_not_found"):
                loc += (str(e.get("ctx", {}).get("discriminator", "kind")).strip("'"),)
            path = _data_path(doc.data, loc)
            problems.append((field_name(path), doc.line(path), _message(e, model, loc)))
        first_field, first_line, first = problems[0]
        rest = [
            f"field {f!r}" + (f" (line {n})" if n is not None else "") + f": {m}"
            for f, n, m in problems[1:]
        ]
        more = ("; also " + "; ".join(rest)) if rest else ""
        raise error(doc.file, first_field, first + more, first_line) from None


# -- physical plausibility ----------------------------------------------------------


@dataclass(frozen=True)
class Range:
    """What a physical value of a file may be: outside ``hard`` an error, outside ``soft`` a warning.

    Attributes
    ----------
    hard, soft : (low, high)
        Bounds (inclusive; ``None`` for none): ``hard`` is what can be physically right,
        ``soft`` what is usual.
    unit : str
        The unit the file writes the value in (``m``, ``mm``, ``N``).
    hint : str
        What went wrong, most likely (``"typed in mm?"``).
    what : str
        The thing the value describes (``"a fruit"``); default: what :func:`check_ranges` is given.
    """

    hard: tuple
    soft: tuple
    unit: str
    hint: str = ""
    what: str = ""


def _outside(value: float, bounds: tuple) -> str:
    low, high = bounds
    if low is not None and value < low:
        return f"below {low:g}"
    if high is not None and value > high:
        return f"above {high:g}"
    return ""


def _matches(data, pattern: Sequence, path: tuple = ()):
    if not pattern:
        yield path, data
        return
    head, rest = pattern[0], pattern[1:]
    if head == "*" and isinstance(data, list):
        for k, item in enumerate(data):
            yield from _matches(item, rest, path + (k,))
    elif isinstance(data, dict) and head in data:
        yield from _matches(data[head], rest, path + (head,))


def check_ranges(
    doc: YamlDocument, ranges: Mapping[tuple, Range], what: str, error=SchemaFileError
) -> None:
    """Check the numbers of ``doc`` that ``ranges`` names (a path, ``'*'`` for every list item).

    A value outside its ``hard`` bounds raises ``error`` (file, field, line); one outside its
    ``soft`` bounds warns (:class:`FilePlausibilityWarning`, with the file, field and line).
    ``what`` names the thing the file describes (``"a gripper"``, ``"a fruit"``).
    """
    for pattern, r in ranges.items():
        for path, value in _matches(doc.data, pattern):
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                continue
            if not math.isfinite(value):
                continue  # the schema refuses these
            name, line = field_name(path), doc.line(path)
            hint, thing = (f" {r.hint}" if r.hint else ""), (r.what or what)
            hard = _outside(value, r.hard)
            if hard:
                raise error(
                    doc.file,
                    name,
                    f"{value:g} {r.unit} cannot be right for {thing} ({hard} {r.unit}):{hint}",
                    line,
                )
            soft = _outside(value, r.soft)
            if soft:
                warnings.warn(
                    f"{doc.file}: field {name!r} (line {line}): {value:g} {r.unit} is unusual for "
                    f"{thing} ({soft} {r.unit}):{hint}",
                    FilePlausibilityWarning,
                    stacklevel=3,
                )
