"""The crop table ``data/crops.csv`` and the validation of a crop report's parameters.

:func:`validate_parameters` checks a report's parameters and converts them to
SI (:class:`~fracgrasp.crop.parameters.CropParameters`).  A rig log is loaded and
fitted there once (:mod:`fracgrasp.friction.riglogs`, :mod:`fracgrasp.friction.identification`),
so a log that cannot give a friction model stops the report at its first cell.
:func:`read_crop_table` reads the table's rows (:class:`CropRecord`), and
:func:`validate_table` checks them all, rig logs included, without a kernel:
what ``python -m fracgrasp validate`` prints and what a batch does before it
starts any report.  Column checks that need a higher floor (gripper and scene
files, :data:`fracgrasp.scene.plant.CROP_ROW_CHECKS`) are passed in by the caller.

The parameters' names, units and defaults are defined in
:mod:`fracgrasp.crop.parameters` (see "Adding a column" there).

Examples
--------
>>> p = validate_parameters({"crop_name": "tomato"})
>>> p.stem_radius, p.max_bend_angle == math.radians(20.0)
(0.0015, True)
>>> validate_parameters({"stem_radius_mm": -1.0})
Traceback (most recent call last):
...
fracgrasp.crop.parameters.CropParameterError: stem_radius_mm must be positive, got -1.0
"""

from __future__ import annotations

import csv
import functools
import hashlib
import math
import re
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..core import paths
from ..core.schema import did_you_mean
from ..core.validation import PlausibilityWarning
from ..friction.identification import fit_friction_table
from ..friction.riglogs import load_rig_logs, sliding_table
from ..mechanics.failure import angle_limit_warning
from ..robots.grippers import load_gripper, min_force_warning
from .parameters import (
    BEHAVIOURS,
    PARAMETER_DEFAULTS,
    PARAMETER_SPECS,
    PROFILES,
    ColumnChecks,
    CropParameterError,
    CropParameters,
    ParameterSpec,
    abscission_values,
    coerce_value,
    default_map_sizes,
    parse_points,
    run_validators,
    unknown_names_error,
)

__all__ = [
    "CropTableError",
    "CropRecord",
    "validate_parameters",
    "read_crop_table",
    "load_crops",
    "resolve_friction_log",
    "RESERVED_NAMES",
    "report_slug",
    "RowCheck",
    "check_record",
    "validate_table",
    "UNCERTAINTY_CVS",
    "CropPlausibilityWarning",
    "CROP_RANGES",
    "UNIT_RANGES",
    "crop_warnings",
    "RowProblem",
    "RUN_SETTINGS",
    "source_sections",
]


RESERVED_NAMES: tuple[str, ...] = ("index.csv", "index.html", "sweep.png", ".fracgrasp.lock")
"""Files a batch writes into its output folder; no report folder may take one of these names."""


def report_slug(text: str) -> str:
    """The folder and file name of a crop's (or sweep point's) report: safe inside ``--out``.

    Only letters, digits, ``.``, ``_`` and ``-`` are kept (runs of anything else
    become ``_``), a leading or trailing dot, dash or underscore is dropped, so
    the name can neither climb out of the output folder (``..``) nor hide; a
    name that a batch uses for its own files (:data:`RESERVED_NAMES`) gets a
    ``_report`` suffix.  Two crops whose slugs differ only in case would share
    a folder on a case-insensitive disk, so tables compare ``slug.lower()``.

    Examples
    --------
    >>> report_slug("sweet pepper / friction_scale=0.8")
    'sweet_pepper_friction_scale-0.8'
    >>> report_slug(".."), report_slug("index.csv"), report_slug("../../etc")
    ('report', 'index.csv_report', 'etc')
    """
    text = re.sub(r"=", "-", str(text).strip())
    text = re.sub(r"[^A-Za-z0-9._-]+", "_", text).strip("._-")
    if not text:
        return "report"
    return text + "_report" if text.lower() in RESERVED_NAMES else text


class CropTableError(ValueError):
    """The crop table itself is malformed (no ``crop_name`` column, an unknown column, a repeated crop)."""


def _mm(x):
    return None if x is None else x * 1e-3


def _mpa(x):
    return None if x is None else x * 1e6


def _positive(name: str, value, origin: str, allow_none: bool = False):
    if value is None:
        if allow_none:
            return None
        raise CropParameterError(name, value, f"{name} is required", origin)
    if not value > 0:
        raise CropParameterError(name, value, f"{name} must be positive, got {value!r}", origin)
    return value


def resolve_friction_log(text: str) -> tuple[Path, ...]:
    """The rig-log files named by a ``friction_log`` value: a file, a folder (its ``*.csv``), or a
    glob pattern; relative to :data:`fracgrasp.core.paths.DATA` unless absolute.  Sorted; may be empty.

    Examples
    --------
    >>> resolve_friction_log("no/such/file.csv")
    ()
    """
    p = Path(text).expanduser()
    if not p.is_absolute():
        p = paths.DATA / p
    if p.is_file():
        return (p,)
    if p.is_dir():
        return tuple(sorted(p.glob("*.csv")))
    if any(ch in p.name for ch in "*?["):
        return tuple(sorted(f for f in p.parent.glob(p.name) if f.is_file()))
    return ()


def _resolve_log(text: str, origin: str) -> tuple[Path, ...]:
    files = resolve_friction_log(text)
    if not files:
        raise CropParameterError(
            "friction_log",
            text,
            f"friction_log {text!r}: no such file, folder or matching files (looked in {paths.DATA} unless absolute)",
            origin,
        )
    return files


def _check_log(path: tuple[Path, ...], text: str, origin: str) -> tuple[str, ...]:
    """A friction log must load, validate and give a fit (>= 3 directions) before the report starts.

    Returns the warnings the loader and the fit raise (implausible units, for
    instance) as text, so that they are shown once, by whoever reports them.
    """

    files = tuple((p, hashlib.sha256(p.read_bytes()).hexdigest()) for p in path)
    try:
        return _log_warnings(files, (load_rig_logs, sliding_table, fit_friction_table))
    except (ValueError, KeyError) as exc:  # RigLogError is a ValueError naming file, column and row
        raise CropParameterError(
            "friction_log", text, f"friction_log {text!r} fails validation: {exc}", origin
        ) from None


@functools.lru_cache(maxsize=32)
def _log_warnings(files: tuple[tuple[Path, str], ...], steps: tuple) -> tuple[str, ...]:
    """The loader's and the fit's warnings for these logs, each given with its content's digest:
    the same unchanged logs are fitted once a process (every row and table check validates them).
    ``steps`` (load, table, fit) are part of the key: a stand-in for one of them computes afresh."""
    load, table, fit = steps
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        fit(table(load([p for p, _ in files])))
    return tuple(dict.fromkeys(str(w.message) for w in caught))


# -- column validators ---------------------------------------------------------


# -- validation ----------------------------------------------------------------


def _choice(v, merged, name: str, allowed: Sequence[str], origin: str) -> str:
    value = (v[name] or "").lower()
    if value not in allowed:
        words = " or ".join(repr(a) for a in allowed) if len(allowed) == 2 else f"one of {allowed}"
        raise CropParameterError(
            name, merged[name], f"{name} must be {words}, got {merged[name]!r}", origin
        )
    return value


def _section_values(v, merged, origin: str) -> dict[str, object]:
    """Stem profile and its dimensions, in m."""
    profile = _choice(v, merged, "stem_profile", PROFILES, origin)
    out: dict[str, object] = dict(
        stem_profile=profile, stem_radius=None, stem_width=None, stem_height=None, stem_points=None
    )
    if profile == "circle":
        out["stem_radius"] = _mm(_positive("stem_radius_mm", v["stem_radius_mm"], origin))
    elif profile in ("square", "rectangle"):
        out["stem_width"] = _mm(_positive("stem_width_mm", v["stem_width_mm"], origin))
        if profile == "rectangle":
            out["stem_height"] = _mm(_positive("stem_height_mm", v["stem_height_mm"], origin))
    else:
        out["stem_points"] = _polygon(v, merged, origin)
    out["stem_length"] = _mm(_positive("stem_length_mm", v["stem_length_mm"], origin))
    fruit_radius = _mm(_positive("fruit_radius_mm", v["fruit_radius_mm"], origin))
    fruit_length = _mm(_positive("fruit_length_mm", v["fruit_length_mm"], origin, allow_none=True))
    out["fruit_radius"] = fruit_radius
    out["fruit_length"] = 2.0 * fruit_radius if fruit_length is None else fruit_length
    return out


def _polygon(v, merged, origin: str) -> tuple[tuple[float, float], ...]:
    if v["stem_points_mm"] is None:
        raise CropParameterError(
            "stem_points_mm", None, "stem_points_mm is required for a polygon stem", origin
        )
    try:
        pts = parse_points(v["stem_points_mm"], 2)
    except (TypeError, ValueError) as exc:
        raise CropParameterError(
            "stem_points_mm", merged["stem_points_mm"], f"stem_points_mm: {exc}", origin
        ) from None
    if len(pts) < 3:
        raise CropParameterError(
            "stem_points_mm",
            merged["stem_points_mm"],
            f"stem_points_mm needs at least 3 points, got {len(pts)}",
            origin,
        )
    return tuple((x * 1e-3, y * 1e-3) for x, y in pts)


def _material_values(v, merged, origin: str) -> dict[str, object]:
    """Behaviour, moduli (Pa), Poisson's ratio and the strength the behaviour needs (Pa)."""
    behaviour = _choice(v, merged, "behaviour", BEHAVIOURS, origin)
    E = _mpa(_positive("youngs_modulus_MPa", v["youngs_modulus_MPa"], origin))
    G = _mpa(_positive("shear_modulus_MPa", v["shear_modulus_MPa"], origin, allow_none=True))
    nu = v["poisson_ratio"]
    if G is None and nu is None:
        raise CropParameterError(
            "shear_modulus_MPa",
            None,
            "give shear_modulus_MPa or poisson_ratio (the twist limit Θ needs R)",
            origin,
        )
    if G is None and not -1.0 < nu < 0.5:
        raise CropParameterError(
            "poisson_ratio", nu, f"poisson_ratio must lie in (-1, 0.5), got {nu!r}", origin
        )
    S_y = _mpa(_positive("yield_strength_MPa", v["yield_strength_MPa"], origin, allow_none=True))
    S_u = _mpa(
        _positive("ultimate_strength_MPa", v["ultimate_strength_MPa"], origin, allow_none=True)
    )
    needed = {
        "ductile": ("yield_strength_MPa", S_y, "S_y, Proposition 1"),
        "brittle": ("ultimate_strength_MPa", S_u, "S_u, Proposition 2"),
    }[behaviour]
    if needed[1] is None:
        raise CropParameterError(
            needed[0], None, f"a {behaviour} stem needs {needed[0]} ({needed[2]})", origin
        )
    if behaviour == "brittle" and S_y is not None:
        raise CropParameterError(
            "yield_strength_MPa",
            v["yield_strength_MPa"],
            f"a brittle stem fails at ultimate_strength_MPa (S_u, Proposition 2) and has no "
            f"yield strength, got yield_strength_MPa = {v['yield_strength_MPa']!r}: leave it "
            "blank, or make the row ductile",
            origin,
        )
    return dict(
        behaviour=behaviour,
        youngs_modulus=E,
        shear_modulus=G,
        poisson_ratio=nu,
        yield_strength=S_y,
        ultimate_strength=S_u,
    )


def _motion_values(v, origin: str) -> dict[str, object]:
    """Δ (bend angle in rad, or tip deflection in m) and Θ (rad) of eq. (9)."""
    deflection = _mm(
        _positive("max_deflection_mm", v["max_deflection_mm"], origin, allow_none=True)
    )
    bend = None
    if deflection is None:
        bend = _positive("max_bend_deg", v["max_bend_deg"], origin)
        if bend >= 180.0:
            raise CropParameterError(
                "max_bend_deg", bend, f"max_bend_deg must be below 180, got {bend!r}", origin
            )
    twist = _positive("max_twist_deg", v["max_twist_deg"], origin)
    return dict(
        max_bend_angle=None if bend is None else math.radians(bend),
        max_twist=math.radians(twist),
        max_deflection=deflection,
    )


def _friction_values(v, origin: str) -> dict[str, object]:
    """The rig log(s) or the three coefficients of eq. (10), and the scale."""
    out: dict[str, object] = dict(friction_log=None, friction_coefficients=None, log_warnings=())
    if v["friction_log"]:
        files = _resolve_log(v["friction_log"], origin)
        out["friction_log"] = files
        out["log_warnings"] = _check_log(files, v["friction_log"], origin)
    else:
        for key in ("friction_mxx", "friction_mxy", "friction_myy"):
            if v[key] is None:
                raise CropParameterError(
                    key, None, f"{key} is required when no friction_log is given", origin
                )
        mxx, mxy, myy = coeffs = (v["friction_mxx"], v["friction_mxy"], v["friction_myy"])
        if mxx <= 0 or myy <= 0 or mxx * myy - mxy * mxy <= 0:
            raise CropParameterError(
                "friction_mxy",
                coeffs,
                f"friction (mxx, mxy, myy) = {coeffs} is not positive definite "
                "(eq. 10 needs mxx > 0, myy > 0, mxx*myy > mxy^2)",
                origin,
            )
        out["friction_coefficients"] = coeffs
    out["friction_scale"] = _positive("friction_scale", v["friction_scale"], origin)
    return out


def _grasp_values(v, merged, origin: str) -> dict[str, object]:
    """Gripper, force limits, pyramid sides, crop position and Q-map sizes."""
    # a gripper name or path; its file is checked by the column validator of fracgrasp.scene.plant
    gripper = str(v["gripper"] or "").strip()
    n_sides = v["n_sides"]
    if n_sides is None or n_sides < 3:
        raise CropParameterError(
            "n_sides",
            merged["n_sides"],
            f"n_sides must be an integer >= 3, got {merged['n_sides']!r}",
            origin,
        )
    try:
        pos = parse_points(v["crop_position_m"], 3)
    except (TypeError, ValueError) as exc:
        raise CropParameterError(
            "crop_position_m", merged["crop_position_m"], f"crop_position_m: {exc}", origin
        ) from None
    if len(pos) != 1:
        raise CropParameterError(
            "crop_position_m",
            merged["crop_position_m"],
            "crop_position_m must be one point 'x y z'",
            origin,
        )
    out: dict[str, object] = dict(
        gripper=gripper,
        scene=str(v["scene"] or "").strip(),
        gripper_force_limit=_positive(
            "gripper_force_limit_N", v["gripper_force_limit_N"], origin, allow_none=True
        ),
        bruise_limit=_positive("bruise_limit_N", v["bruise_limit_N"], origin),
        n_sides=n_sides,
        conservative_cones=bool(v["conservative_cones"]),
        crop_position=pos[0],
    )
    for key, default in default_map_sizes().items():
        n = v[key] if v[key] is not None else default
        if n < 2:
            raise CropParameterError(
                key, merged[key], f"{key} must be at least 2, got {merged[key]!r}", origin
            )
        out[key] = n
    return out


UNCERTAINTY_CVS: tuple[str, ...] = ("friction_cv", "stem_radius_cv", "strength_cv", "fruit_size_cv")
"""The coefficients of variation of the Monte Carlo P(success) (:func:`fracgrasp.scene.uncertainty.crop_uncertainty`)."""


def _uncertainty_values(v, origin: str) -> dict[str, object]:
    """The coefficients of variation: each empty (its default) or in [0, 2)."""
    out: dict[str, object] = {}
    for key in UNCERTAINTY_CVS:
        cv = v[key]
        if cv is not None and not 0.0 <= cv < 2.0:
            raise CropParameterError(
                key, cv, f"{key} must be a coefficient of variation in [0, 2), got {cv!r}", origin
            )
        out[key] = cv
    return out


def validate_parameters(
    params: Mapping[str, object], origin: str = "", checks: ColumnChecks | None = None
) -> CropParameters:
    """Check a report's parameters and convert them to SI: the first thing the report does.

    Parameters
    ----------
    params : mapping
        Parameter name -> value in the person-facing units of :data:`PARAMETERS`
        (missing names take their default).  Unknown names are an error with a
        did-you-mean, so a misspelt override cannot be silently ignored.
    origin : str
        Where the parameters came from (``"crops.csv line 4 (cherry)"``);
        prefixed to every error message.
    checks : mapping of column name -> checks, optional
        Run after the built-in ones (:func:`fracgrasp.crop.parameters.run_validators`);
        the report, the batch and ``validate`` pass
        :data:`fracgrasp.scene.plant.CROP_ROW_CHECKS` (gripper and scene files).

    Raises
    ------
    CropParameterError
        Naming the parameter and its value: an unknown name, a wrong kind, a
        non-positive size, modulus or strength, a missing strength for the
        chosen behaviour, a friction log that is missing or fails validation,
        or one of ``checks``.
    """
    _raise_row_problems(params, origin)
    unknown = sorted(set(params) - set(PARAMETER_SPECS))
    if unknown:
        raise unknown_names_error(
            unknown, sorted(PARAMETER_SPECS), "the parameters", origin, params[unknown[0]]
        )
    merged = {**PARAMETER_DEFAULTS, **dict(params)}
    v = {
        name: coerce_value(PARAMETER_SPECS[name], merged[name], origin) for name in PARAMETER_SPECS
    }
    if not v["crop_name"]:
        raise CropParameterError(
            "crop_name", merged["crop_name"], "crop_name must be non-empty text", origin
        )
    values: dict[str, Any] = {
        **_section_values(v, merged, origin),
        **_material_values(v, merged, origin),
        **_motion_values(v, origin),
        **_friction_values(v, origin),
        **_grasp_values(v, merged, origin),
        **_uncertainty_values(v, origin),
        **abscission_values(v, origin),
    }
    run_validators(v, origin, checks or {})
    p = CropParameters(crop_name=v["crop_name"], raw=v, **values)
    _warn_implausible(p, v, origin)
    return p


class CropPlausibilityWarning(PlausibilityWarning):
    """A crop row's value that parses but is outside what a stem or a fruit can be (units mixed?)."""


CROP_RANGES: dict[str, tuple[float | None, float | None, str]] = {
    "stem_radius_mm": (0.05, 50.0, "a stem's radius in mm"),
    "stem_width_mm": (0.1, 100.0, "a stem's width in mm"),
    "stem_height_mm": (0.1, 100.0, "a stem's height in mm"),
    "stem_length_mm": (0.5, 1000.0, "a beam length in mm"),
    "fruit_radius_mm": (1.0, 500.0, "a fruit's radius in mm"),
    "fruit_length_mm": (1.0, 2000.0, "a fruit's length in mm"),
    "youngs_modulus_MPa": (0.1, 50000.0, "a stem's Young's modulus in MPa"),
    "shear_modulus_MPa": (0.05, 25000.0, "a stem's shear modulus in MPa"),
    "bruise_limit_N": (0.05, 1000.0, "a fruit's bruise limit in N per finger"),
}
"""Usual values of a crop row's columns (``low, high, what``): outside them a
:class:`CropPlausibilityWarning`.  A column not named here is checked by its unit
(:data:`UNIT_RANGES`), so a new column is checked without an edit."""

UNIT_RANGES: dict[str, tuple[float | None, float | None, str]] = {
    "_mm": (0.01, 5000.0, "a size in mm"),
    "_MPa": (0.001, 100000.0, "a modulus or strength in MPa"),
    "_N": (0.001, 10000.0, "a force in N"),
}
"""Usual values of any float column by the unit its name ends with (see :data:`CROP_RANGES`)."""


def _range_of(name: str):
    if name in CROP_RANGES:
        return CROP_RANGES[name]
    for suffix, r in UNIT_RANGES.items():
        if name.endswith(suffix):
            return r
    return None


def crop_warnings(p: CropParameters) -> list[str]:
    """The plausibility warnings of a validated row, in words (each once): what ``validate`` prints.

    A value outside its usual range (:data:`CROP_RANGES`, :data:`UNIT_RANGES`: a stem radius
    of 0.0009 mm, metres typed in mm), a twist limit above half a turn
    (:func:`fracgrasp.mechanics.failure.angle_limit_warning`, the words ``failure_wrench``
    uses), and a strength above Young's modulus (:class:`fracgrasp.mechanics.materials.Material`'s
    words) -- the same words the report's planning raises, so a report lists each once.
    """
    out = []
    for name, value in p.raw.items():
        r = _range_of(name)
        spec = PARAMETER_SPECS.get(name)
        if r is None or spec is None or spec.kind != "float" or not isinstance(value, float):
            continue
        low, high, what = r
        if (low is not None and value < low) or (high is not None and value > high):
            out.append(
                f"{name} = {value:g} is outside the usual range of {what} "
                f"({low:g} to {high:g}): typed in another unit (m for mm, Pa for MPa)?"
            )
    twist = angle_limit_warning("max_twist", p.max_twist)
    if twist is not None:
        out.append(twist)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", PlausibilityWarning)
        p.material()  # its own warnings: a strength above E
    out.extend(str(w.message) for w in caught if issubclass(w.category, PlausibilityWarning))
    return list(dict.fromkeys(out))


def _warn_implausible(p: CropParameters, v, origin: str) -> None:
    """Warn each of :func:`crop_warnings`; a stem the material model refuses is a row error."""
    try:
        found = crop_warnings(p)
    except ValueError as exc:  # Material's checks across fields (S_u below S_y, ...)
        text = str(exc)
        field = next((n for n in PARAMETER_SPECS if n.rsplit("_", 1)[0] in text), "behaviour")
        raise CropParameterError(
            field, v.get(field), f"the stem's material: {text}", origin
        ) from None
    for message in found:
        warnings.warn(message, CropPlausibilityWarning, stacklevel=3)


class RowProblem(str):
    """A crop-table cell that cannot be read as written (a short or long row, a value without a
    source): its text, and the problem in words, which fails that row only.

    A ``str`` so that the row's other bookkeeping (names, JSON) is unchanged;
    :func:`validate_parameters` refuses a row holding one, naming the problem.
    """

    problem: str
    column: str

    def __new__(cls, text: str, column: str, problem: str):
        out = super().__new__(cls, text)
        out.problem = problem
        out.column = column
        return out


def _raise_row_problems(params: Mapping[str, object], origin: str) -> None:
    problems = [v for v in params.values() if isinstance(v, RowProblem)]
    if problems:
        first = problems[0]
        raise CropParameterError(
            first.column, str(first), "; ".join(dict.fromkeys(q.problem for q in problems)), origin
        )


# -- the crop table ------------------------------------------------------------

SOURCE_SUFFIX = "_src"
"""A value column ``x`` has its source in column ``x_src``."""

TABLE_REQUIRED = ("crop_name",)
TABLE_EXTRA = ("notes",)
"""Columns the table may hold besides parameters and their sources."""

_NOT_IN_TABLE = ("map_positions", "map_orientations")


@dataclass(frozen=True)
class CropRecord:
    """One row of the crop table: the report parameters it sets and where each value comes from.

    Attributes
    ----------
    name : str
        ``crop_name``.
    line : int
        Line number in the CSV file (the header is line 1).
    values : dict
        Parameter name -> value as written (numbers parsed, blanks dropped).
    sources : dict
        Parameter name -> its source text (``x_src`` column).
    notes : str
    path : Path
    missing_columns : tuple of str
        Parameters with a default (the paper's tomato's) that the table has no column for:
        this row takes those defaults, and :func:`check_record` says so (except the
        :data:`RUN_SETTINGS`).
    """

    name: str
    line: int
    values: Mapping[str, object]
    sources: Mapping[str, str]
    notes: str = ""
    path: Path | None = None
    missing_columns: tuple[str, ...] = ()  # described above (see also RUN_SETTINGS)

    @property
    def origin(self) -> str:
        """``'crops.csv line 4 (cherry)'``: how error messages name this row."""
        fname = self.path.name if self.path is not None else "crop table"
        return f"{fname} line {self.line} ({self.name})"

    @property
    def estimates(self) -> list[str]:
        """The parameters whose source says they are estimates."""
        return [k for k, s in self.sources.items() if s.lower().startswith("estimate")]

    def parameters(self) -> dict[str, object]:
        """The report parameters of this row (papermill overrides; defaults fill the rest).

        Every parameter the table has a column for is set, blank ones to
        ``None``, so a blank cell never silently inherits the tomato default.
        """
        return dict(self.values)

    def validate(self, checks: ColumnChecks | None = None) -> CropParameters:
        """:func:`validate_parameters` with this row named in every error."""
        return validate_parameters(self.parameters(), origin=self.origin, checks=checks)


def _parse_cell(spec: ParameterSpec, text: str):
    text = text.strip()
    if text == "":
        return None
    if spec.kind in ("float", "int"):
        try:
            out = float(text)
        except ValueError:
            return text  # left for validate_parameters to reject with its message
        if spec.kind == "int" and out.is_integer():
            return int(out)
        return out
    return text


def _table_lines(path: Path) -> list[tuple[int, str]]:
    """The table's non-comment lines with their line numbers; UTF-8, with or without a BOM."""
    data = path.read_bytes()
    try:
        text = data.decode("utf-8-sig")  # Excel's "CSV UTF-8" starts with a byte-order mark
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        raise CropTableError(
            f"{path}: line {line} is not UTF-8 text (byte 0x{data[exc.start]:02x}); "
            "save the table as UTF-8 (in Excel: 'CSV UTF-8')"
        ) from None
    lines = text.splitlines(keepends=True)
    return [(n, ln) for n, ln in enumerate(lines, start=1) if not ln.lstrip().startswith("#")]


def _check_header(path: Path, header: Sequence[str]) -> None:
    """The table's own problems (exit 2): a missing ``crop_name``, a column twice, an unknown column."""
    for col in TABLE_REQUIRED:
        if col not in header:
            raise CropTableError(f"{path.name}: missing column {col!r}")
    seen = set()
    for col in header:
        if col in seen:
            raise CropTableError(f"{path.name}: column {col!r} appears twice in the header")
        seen.add(col)
    known = [c for c in PARAMETER_SPECS if c not in _NOT_IN_TABLE]
    known_all = [*known, *(c + SOURCE_SUFFIX for c in known if c != "crop_name"), *TABLE_EXTRA]
    for col in header:
        base = col[: -len(SOURCE_SUFFIX)] if col.endswith(SOURCE_SUFFIX) else col
        if col in TABLE_EXTRA:
            continue
        if base not in PARAMETER_SPECS or base in _NOT_IN_TABLE:
            raise CropTableError(
                f"{path.name}: unknown column {col!r}{did_you_mean(col, known_all)}; "
                f"the columns are the report's parameters {known}, each with its source "
                f"column (x{SOURCE_SUFFIX}), and {list(TABLE_EXTRA)}"
            )


RUN_SETTINGS: tuple[str, ...] = (
    "friction_scale",
    "n_sides",
    "conservative_cones",
    "crop_position_m",
    "map_positions",
    "map_orientations",
)
"""Parameters that say how a report runs, not what the crop is: a table may leave their columns
out (they take their defaults without a word).  Any other parameter with a default that the
table has no column for is named in a warning on every row (:attr:`CropRecord.missing_columns`)."""


def _missing_columns(header: Sequence[str]) -> tuple[str, ...]:
    """Parameters with a default (the paper's tomato's) that the table has no column for."""
    return tuple(
        spec.name
        for spec in PARAMETER_SPECS.values()
        if spec.name not in header
        and spec.name not in RUN_SETTINGS
        and spec.name not in _NOT_IN_TABLE
        and spec.default not in (None, "")
    )


def source_sections(path: Path) -> frozenset[str] | None:
    """The section names (``## name``) of the ``crops_sources.md`` beside a crop table, or None."""
    notes = Path(path).with_name("crops_sources.md")
    if not notes.is_file():
        return None
    text = notes.read_text(encoding="utf-8", errors="replace")
    return frozenset(ln[3:].strip() for ln in text.splitlines() if ln.startswith("## "))


_SECTION = re.compile(r"\(([^()]+)\)\s*$")


def _source_problem(col: str, src: str, sections: frozenset[str] | None) -> str | None:
    """An ``estimate: ... (name)`` source whose section ``name`` the sources file does not have."""
    m = _SECTION.search(src)
    if sections is None or not src.lower().startswith("estimate") or m is None:
        return None
    name = m.group(1).strip()
    if name in sections:
        return None
    return (
        f"{col}{SOURCE_SUFFIX} = {src!r} names the section {name!r}, which crops_sources.md "
        f"does not have{did_you_mean(name, sections)}; its sections: {sorted(sections)}"
    )


def _row_values(header, row, sections: frozenset[str] | None, name: str) -> tuple[dict, dict]:
    """A row's parameter values and their sources.

    A cell that cannot be taken as written becomes a :class:`RowProblem`, which fails this
    row only: a value without a source (or without a source column), a source naming a
    section that ``crops_sources.md`` lacks, and (on ``crop_name``) a row with fewer or more
    cells than the header.
    """
    values: dict[str, object] = {}
    sources: dict[str, str] = {}
    for col in header:
        if col.endswith(SOURCE_SUFFIX) or col in TABLE_EXTRA:
            continue
        text = row.get(col) or ""
        values[col] = _parse_cell(PARAMETER_SPECS[col], text)
        if col == "crop_name" or not text.strip():
            continue
        src_col = col + SOURCE_SUFFIX
        src = (row.get(src_col) or "").strip()
        problem = None
        if src_col not in header:
            problem = f"{col} = {text.strip()!r} has no source: the table has no column {src_col!r}"
        elif not src:
            problem = f"{col} = {text.strip()!r} has no source in {src_col!r}"
        else:
            problem = _source_problem(col, src, sections)
            sources[col] = src
        if problem is not None:
            values[col] = RowProblem(text.strip(), col, problem)
    cells = sum(row.get(c) is not None for c in header) + len(row.get(None) or [])
    if row.get(None):  # DictReader's restkey: cells past the header
        extra = [c for c in row[None]]
        values["crop_name"] = RowProblem(
            name,
            "crop_name",
            f"the row has {cells} cells and the header {len(header)}: extra cells {extra} "
            "(a value holding a comma needs quotes)",
        )
    elif any(row.get(c) is None for c in header):  # DictReader's restval: a short row
        first = next(c for c in header if row.get(c) is None)
        values["crop_name"] = RowProblem(
            name,
            "crop_name",
            f"the row is short: {cells} cells, the header has {len(header)} (its cells stop "
            f"before column {first!r}; a comma missing?)",
        )
    return values, sources


def read_crop_table(path: Path | str | None = None) -> list[CropRecord]:
    """Read ``data/crops.csv`` (or ``path``) into :class:`CropRecord` rows.

    The table's own structure is checked here and a broken table raises
    :class:`CropTableError` naming the file, the line and the column: text
    that is not UTF-8 (a byte-order mark, as Excel writes, is fine), an
    unknown column (with a "did you mean"), a column given twice, a missing
    ``crop_name`` column or cell, or two rows with the same crop (names compared
    ignoring case and spacing, as their report folders would be: :func:`report_slug`).

    A problem of one row fails that row only (each its own message, as a
    :class:`RowProblem` cell that :meth:`CropRecord.validate` refuses): a row with
    fewer cells than the header (short) or more (extra cells), a value without a
    source or without a source column, and an ``estimate: ... (name)`` source whose
    section ``name`` the ``crops_sources.md`` beside the table does not have.  A
    parameter with a default that the table has no column for is not an error:
    :func:`check_record` names it in a warning (:data:`RUN_SETTINGS` excepted).  The
    *values* are checked by :meth:`CropRecord.validate` (:func:`validate_table`
    checks every row), so one bad row does not stop a batch.
    """
    path = Path(path) if path is not None else paths.data_path("crops.csv")
    if not path.is_file():
        raise CropTableError(f"{path}: no such crop table")
    numbered = _table_lines(path)
    reader = csv.DictReader(ln for _, ln in numbered)
    header = reader.fieldnames or []
    _check_header(path, header)
    sections = source_sections(path)
    missing = _missing_columns(header)
    records: list[CropRecord] = []
    seen: dict[str, tuple[str, int]] = {}
    # File line numbers of the data rows, for messages: comment and blank lines are
    # not rows (DictReader skips blank ones), and the first line left is the header.
    real_lines = [n for n, ln in numbered if ln.strip()][1:]
    for i, row in enumerate(reader):
        line = real_lines[i] if i < len(real_lines) else i + 2
        name = (row.get("crop_name") or "").strip()
        if not name:
            raise CropTableError(f"{path.name} line {line}: crop_name is empty")
        key = report_slug(name).lower()
        if key in seen:
            first, first_line = seen[key]
            if first == name:
                raise CropTableError(
                    f"{path.name} line {line}: crop_name {name!r} repeats line {first_line}"
                )
            raise CropTableError(
                f"{path.name} line {line}: crop_name {name!r} is the same crop as {first!r} "
                f"on line {first_line} (names are compared ignoring case and spacing: "
                "each crop gets one report folder)"
            )
        seen[key] = (name, line)
        values, sources = _row_values(header, row, sections, name)
        notes = row.get("notes") if isinstance(row.get("notes"), str) else ""
        records.append(
            CropRecord(name, line, values, sources, (notes or "").strip(), path, missing)
        )
    return records


def load_crops(path: Path | str | None = None) -> dict[str, CropParameters]:
    """The crop table, every row validated: crop name -> :class:`CropParameters`.

    Raises the first row's :class:`CropParameterError`, which names the file,
    line, crop and field.  Use :func:`read_crop_table` to get the rows without
    stopping at a bad one.
    """
    return {rec.name: rec.validate() for rec in read_crop_table(path)}


@dataclass(frozen=True)
class RowCheck:
    """The verdict of :func:`validate_table` on one row.

    Attributes
    ----------
    record : CropRecord
    error : CropParameterError or None
        None when the row is valid.
    warnings : tuple of str
        Warnings raised while checking it (a rig log with implausible units...).
    """

    record: CropRecord
    error: CropParameterError | None
    warnings: tuple[str, ...] = ()

    @property
    def ok(self) -> bool:
        return self.error is None


def check_record(
    rec: CropRecord,
    overrides: Mapping[str, object] | None = None,
    checks: ColumnChecks | None = None,
) -> RowCheck:
    """:meth:`CropRecord.validate` with ``overrides`` applied, caught into a :class:`RowCheck`.

    Its warnings, each once: those raised while validating (rig logs, :func:`crop_warnings`),
    a gripper whose least force exceeds the row's bruise limit (:func:`fracgrasp.robots.grippers.min_force_warning`),
    and the columns the table leaves out (:attr:`CropRecord.missing_columns`).
    """
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            p = validate_parameters(
                {**rec.parameters(), **dict(overrides or {})}, rec.origin, checks
            )
        except CropParameterError as exc:
            return RowCheck(rec, exc, tuple(dict.fromkeys(str(w.message) for w in caught)))
    found = [str(w.message) for w in caught] + list(p.log_warnings)
    found += _gripper_warnings(p)
    taken = {n: PARAMETER_DEFAULTS[n] for n in rec.missing_columns if n not in (overrides or {})}
    if taken:
        found.append(
            f"the table has no column for {sorted(taken)}: this row takes the report template's "
            f"defaults {taken}; add the columns (blank where a row has no value) to say so"
        )
    return RowCheck(rec, None, tuple(dict.fromkeys(found)))


def _gripper_warnings(p: CropParameters) -> list[str]:
    """The row's gripper cannot squeeze within the row's limits (:func:`fracgrasp.robots.grippers.min_force_warning`)."""
    try:
        spec = load_gripper(p.gripper)
    except (ValueError, OSError):
        return []  # a bad gripper file is the gripper column check's error
    message = min_force_warning(spec, p.bruise_limit, p.gripper_force_limit)
    return [] if message is None else [message]


def validate_table(
    path: Path | str | None = None,
    overrides: Mapping[str, object] | None = None,
    checks: ColumnChecks | None = None,
) -> list[RowCheck]:
    """Check every row of a crop table, rig logs included, without starting a kernel.

    What ``python -m fracgrasp validate data/crops.csv`` prints, and what a
    batch does before it starts any report.  A broken table (its structure)
    raises :class:`CropTableError`; a bad row is a :class:`RowCheck` with its
    error, and the other rows are still checked.

    Examples
    --------
    >>> checks = validate_table()
    >>> all(c.ok for c in checks), "tomato" in [c.record.name for c in checks]
    (True, True)
    """
    return [check_record(rec, overrides, checks) for rec in read_crop_table(path)]
