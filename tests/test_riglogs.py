"""Rig-log format: validation messages (file, column, row) and sliding-phase extraction."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pandas as pd
import pytest
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation
from tiers import property_tiers

from fracgrasp.core.logfiles import read_log_header as shared_read_log_header
from fracgrasp.friction.identification import fit_friction_table
from fracgrasp.friction.riglogs import (
    RIG_LOG_COLUMNS,
    RigLogError,
    RigLogPlausibilityWarning,
    extract_sliding,
    finger_forces,
    load_rig_log,
    read_log_header,
    sliding_table,
    write_rig_log,
)

BIAS = np.array([0.3, -0.2, 0.15])
IDENTITY = np.eye(3)


def _synthetic(direction_deg=40.0, fn=2.0, mu=0.25, frame=IDENTITY, peak=1.5, rate=100.0):
    """A noise-free log: 0.2 s free, 0.3 s press, 1 s slide (peak in the first 50 ms), 0.1 s release."""
    t = np.arange(0, 1.6, 1 / rate)
    phase = np.where(
        t < 0.2, "free", np.where(t < 0.5, "press", np.where(t < 1.5, "slide", "release"))
    )
    contact = np.isin(phase, ["press", "slide"])
    normal = np.where(contact, fn, 0.0)
    ft = np.where(phase == "slide", mu * fn, 0.0)
    ft = np.where((phase == "slide") & (t < 0.55), peak * mu * fn, ft)  # static peak
    u = np.array([math.cos(math.radians(direction_deg)), math.sin(math.radians(direction_deg))])
    local = np.column_stack([-ft * u[0], -ft * u[1], -normal])
    force = local @ frame + BIAS
    df = pd.DataFrame(
        {
            "time_s": t,
            "direction_deg": direction_deg,
            "normal_setpoint_N": np.where(contact, fn, 0.0),
            "normal_raw_N": normal,
            "normal_filtered_N": normal,
            "ft_fx_N": force[:, 0],
            "ft_fy_N": force[:, 1],
            "ft_fz_N": force[:, 2],
            "ft_tx_Nm": 0.0,
            "ft_ty_Nm": 0.0,
            "ft_tz_Nm": 0.0,
            "phase": phase,
        }
    )
    meta = {
        "simulated": "yes",
        "material": "test",
        "contact_tangent_x_ft": " ".join(repr(float(v)) for v in frame[0]),
        "contact_normal_ft": " ".join(repr(float(v)) for v in frame[2]),
    }
    return df, meta


@pytest.fixture
def good_log(tmp_path):
    df, meta = _synthetic()
    return write_rig_log(tmp_path / "good_simulated.csv", df, meta, float_format="%.17g")


def _n_header(path):
    return sum(1 for line in open(path) if line.startswith("#"))


def _edit(path, row, column, value):
    """Set data row ``row`` (1-based) of ``column`` to the text ``value``."""
    lines = open(path).read().splitlines()
    h = _n_header(path)
    cols = lines[h].split(",")
    cells = lines[h + row].split(",")
    cells[cols.index(column)] = value
    lines[h + row] = ",".join(cells)
    open(path, "w").write("\n".join(lines) + "\n")
    return h + 1 + row  # file line of that row


def _expect(path, column, row=None, match=""):
    with pytest.raises(RigLogError) as info:
        load_rig_log(path)
    msg = str(info.value)
    assert path.name in msg and info.value.file == str(path)
    assert f"column {column!r}" in msg and info.value.column == column
    if row is not None:
        assert f"row {row}" in msg and info.value.row == row
    assert match in msg, msg
    return info.value


def test_good_log_loads(good_log):
    log = load_rig_log(good_log)
    assert log.simulated and log.material == "test"
    assert set(RIG_LOG_COLUMNS) <= set(log.data.columns)
    assert log.data["time_s"].dtype == float


def _header(path):
    return "".join(line for line in open(path) if line.startswith("#"))


def test_missing_column(good_log):
    df = pd.read_csv(good_log, comment="#").drop(columns=["ft_fy_N"])
    p = good_log.with_name("missing.csv")
    p.write_text(_header(good_log) + df.to_csv(index=False))
    _expect(p, "ft_fy_N", match="missing required column")


def test_misspelled_column_suggests_the_closest_name(good_log):
    text = good_log.read_text().replace("normal_filtered_N", "normal_filterd_N")
    p = good_log.with_name("misspelled.csv")
    p.write_text(text)
    err = _expect(p, "normal_filtered_N", match="did you mean 'normal_filtered_N'")
    assert "'normal_filterd_N'" in str(err)


def test_non_numeric_value(good_log):
    line = _edit(good_log, 37, "ft_fx_N", "0.3O1")
    err = _expect(good_log, "ft_fx_N", 37, match="non-numeric value '0.3O1'")
    assert err.line == line and f"line {line}" in str(err)


@pytest.mark.parametrize("text", ["nan", "", "NaN"])
def test_nan_value(good_log, text):
    _edit(good_log, 12, "normal_raw_N", text)
    _expect(good_log, "normal_raw_N", 12, match="NaN or missing value")


def test_negative_normal_force_while_sliding(good_log):
    _edit(good_log, 80, "normal_filtered_N", "-0.5")  # t = 0.79 s: sliding
    _expect(
        good_log, "normal_filtered_N", 80, match="negative normal force -0.5 N during phase 'slide'"
    )


def test_negative_setpoint_anywhere(good_log):
    _edit(good_log, 3, "normal_setpoint_N", "-1")
    _expect(good_log, "normal_setpoint_N", 3, match="negative normal force")


def test_load_cell_noise_below_zero_out_of_contact_is_accepted(good_log):
    _edit(good_log, 5, "normal_raw_N", "-0.01")  # free phase: noise around zero
    assert load_rig_log(good_log).data["normal_raw_N"].iloc[4] == -0.01


def test_no_sliding_phase(good_log):
    text = good_log.read_text().replace(",slide\n", ",press\n")
    good_log.write_text(text)
    _expect(good_log, "phase", match="no sliding phase")


def test_unknown_phase(good_log):
    _edit(good_log, 60, "phase", "sliding")
    _expect(good_log, "phase", 60, match="unknown phase 'sliding'")


def test_time_must_increase(good_log):
    _edit(good_log, 20, "time_s", "0.1")
    _expect(good_log, "time_s", 20, match="time must increase")


def test_write_requires_the_simulated_flag(tmp_path):
    df, meta = _synthetic()
    meta.pop("simulated")
    with pytest.raises(ValueError, match="simulated"):
        write_rig_log(tmp_path / "x.csv", df, meta)


def extraction_recovers_forces_in_any_sensor_frame(tmp_path_factory, direction, fn, mu, euler):
    frame = (
        Rotation.from_euler("xyz", euler).as_matrix().T
    )  # rows: contact axes in the sensor frame
    df, meta = _synthetic(direction, fn, mu, frame)
    path = write_rig_log(tmp_path_factory.mktemp("x") / "r.csv", df, meta, float_format="%.17g")
    log = load_rig_log(path)
    s = extract_sliding(log)
    np.testing.assert_allclose(s.tangential_N, mu * fn, rtol=1e-9)
    np.testing.assert_allclose(s.normal_N, fn, rtol=1e-12)
    np.testing.assert_allclose(extract_sliding(log, normal_source="ft").normal_N, fn, rtol=1e-9)
    np.testing.assert_allclose(np.degrees(s.direction_rad), direction, atol=1e-9)
    assert s.time_s.min() >= 0.55 - 1e-9  # the static peak and its settling are skipped
    np.testing.assert_allclose(s.static_peak_N, 1.5 * mu * fn, rtol=1e-9)
    row = sliding_table(log).iloc[0]
    assert row["mu"] == pytest.approx(mu, rel=1e-9)
    assert row["friction_angle_deg"] == pytest.approx(180.0, abs=1e-6)


# one body in both tiers (tests/tiers.py): its first 8 examples here, all 25 in the slow tier
(
    test_extraction_recovers_forces_in_any_sensor_frame,
    test_extraction_recovers_forces_in_any_sensor_frame_25,
) = property_tiers(
    extraction_recovers_forces_in_any_sensor_frame,
    st.floats(-180, 180),
    st.floats(0.2, 8.0),
    st.floats(0.05, 1.0),
    st.lists(st.floats(-math.pi, math.pi), min_size=3, max_size=3),
    examples=25,
    default=8,
)


def test_bias_must_be_removable(good_log):
    text = good_log.read_text().replace(",free\n", ",release\n")
    good_log.write_text(text)
    log = load_rig_log(good_log)
    with pytest.raises(RigLogError, match="no 'free'"):
        extract_sliding(log)
    raw = extract_sliding(log, remove_bias=False)
    # Without the bias removed the tangential force is off by the bias' tangential part.
    assert not np.allclose(raw.tangential_N, 0.25 * 2.0, rtol=1e-3)


def test_fixed_skip(good_log):
    log = load_rig_log(good_log)
    s = extract_sliding(log, skip_s=0.3)
    assert s.time_s.min() == pytest.approx(0.8)
    with pytest.raises(RigLogError, match="no steady samples"):
        extract_sliding(log, skip_s=5.0)


def test_contact_forces_are_the_bias_free_forces_on_the_finger(good_log):
    log = load_rig_log(good_log)
    local = finger_forces(log)
    phase = log.data["phase"].to_numpy()
    u = np.array([math.cos(math.radians(40.0)), math.sin(math.radians(40.0))])
    np.testing.assert_allclose(local[phase == "free"], 0.0, atol=1e-12)
    steady = (phase == "slide") & (log.data["time_s"].to_numpy() > 0.6)
    np.testing.assert_allclose(
        local[steady, :2], np.tile(-0.25 * 2.0 * u, (steady.sum(), 1)), atol=1e-12
    )
    np.testing.assert_allclose(local[phase == "press", 2], -2.0, atol=1e-12)
    np.testing.assert_allclose(
        finger_forces(log, remove_bias=False)[phase == "free"],
        np.tile(BIAS, ((phase == "free").sum(), 1)),
        atol=1e-12,
    )


def test_read_log_header(good_log):
    meta, n = read_log_header(good_log)
    assert n == _n_header(good_log)
    assert (
        meta["simulated"] == "yes"
        and meta["format"] == "fracgrasp-riglog/1"
        and meta["material"] == "test"
    )


# -- header keys --------------------------------------------------------------------------------
def _without_header_key(path, key):
    lines = [ln for ln in path.read_text().splitlines(True) if not ln.startswith(f"# {key}:")]
    path.write_text("".join(lines))


@pytest.mark.parametrize(
    "key", ["format", "simulated", "contact_normal_ft", "contact_tangent_x_ft"]
)
def test_a_required_header_key_that_is_missing_is_refused(good_log, key):
    # Before: a missing format/simulated key was read anyway and a missing frame defaulted to 0 0 1.
    _without_header_key(good_log, key)
    with pytest.raises(RigLogError, match=f"missing header key '{key}'|header '{key}'") as info:
        load_rig_log(good_log)
    assert info.value.file == str(good_log)


def test_an_unknown_format_version_is_refused(good_log):
    good_log.write_text(good_log.read_text().replace("fracgrasp-riglog/1", "fracgrasp-riglog/2"))
    with pytest.raises(RigLogError, match="unknown format version 'fracgrasp-riglog/2'"):
        load_rig_log(good_log)


def test_simulated_must_say_yes_or_no(good_log):
    good_log.write_text(good_log.read_text().replace("# simulated: yes", "# simulated: maybe"))
    with pytest.raises(RigLogError, match="'simulated' must be 'yes' or 'no'"):
        load_rig_log(good_log)


def test_the_writer_refuses_a_log_without_a_contact_frame(tmp_path):
    df, meta = _synthetic()
    meta.pop("contact_normal_ft")
    with pytest.raises(ValueError, match="contact_normal_ft"):
        write_rig_log(tmp_path / "x.csv", df, meta)


# -- plausibility -------------------------------------------------------------------------------
def _quiet_load(path, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        return load_rig_log(path, **kw)


def test_a_sound_log_loads_without_warnings(good_log):
    assert _quiet_load(good_log).warnings == ()


def _log_with_frame(tmp_path, data_frame, stated_frame, name="x.csv", **synth):
    df, _ = _synthetic(frame=data_frame, **synth)
    _, meta = _synthetic(frame=stated_frame)
    return write_rig_log(tmp_path / name, df, meta, float_format="%.17g")


@pytest.mark.parametrize(
    "stated",
    [
        np.array([[1.0, 0, 0], [0, 1, 0], [0, 0, -1.0]]),  # normal typed outward
        np.array([[0, 0, 1.0], [0, 1, 0], [-1.0, 0, 0]]),  # normal typed along tangent x
    ],
)
def test_a_contact_normal_that_does_not_match_the_data_warns(tmp_path, stated):
    # Before: any unit vector was accepted and the fit projected onto the wrong plane.
    path = _log_with_frame(tmp_path, IDENTITY, stated)
    with pytest.warns(RigLogPlausibilityWarning, match="off the stated contact normal"):
        log = load_rig_log(path)
    assert len(log.warnings) == 1 and log.warnings[0].startswith("x.csv: ")
    with pytest.raises(RigLogError, match="contact_normal_ft.*strict=True"):
        load_rig_log(path, strict=True)
    table = sliding_table(log)
    assert table["warnings"].iloc[0] == log.warnings  # carried to the fit


def test_the_normal_check_accepts_friction_up_to_the_plausible_limit(tmp_path):
    path = _log_with_frame(tmp_path, IDENTITY, IDENTITY, mu=2.5)  # f_n / |f| = 0.37 > 0.316
    assert _quiet_load(path).warnings == ()


@pytest.mark.parametrize("factor, columns", [(1000.0, "all"), (1e-3, "all"), (1e-3, "load cell")])
def test_a_load_cell_in_other_units_than_the_ft_sensor_warns(good_log, factor, columns):
    # Before: a load cell logged in mN (x1000) loaded and fitted mu 1000 times too small.
    df = pd.read_csv(good_log, comment="#")
    scaled = ("normal_raw_N", "normal_filtered_N") + (
        ("normal_setpoint_N",) if columns == "all" else ()
    )
    for col in scaled:
        df[col] *= factor
    _, meta = _synthetic()
    path = write_rig_log(good_log.with_name("mN.csv"), df, meta, float_format="%.17g")
    with pytest.warns(RigLogPlausibilityWarning, match="load cell reads .* times the F/T force"):
        log = load_rig_log(path)
    ratio = float(log.warnings[0].split("reads ")[1].split(" times")[0])
    assert ratio == pytest.approx(factor * 2.0 / math.hypot(2.0, 0.25 * 2.0), rel=0.05)


def test_a_direction_column_in_radians_warns(tmp_path):
    a, meta = _synthetic(direction_deg=math.radians(30.0))
    b, _ = _synthetic(direction_deg=math.radians(120.0))
    b["time_s"] += a["time_s"].iloc[-1] + 0.01
    path = write_rig_log(tmp_path / "rad.csv", pd.concat([a, b]), meta, float_format="%.17g")
    with pytest.warns(RigLogPlausibilityWarning, match="radians typed as degrees"):
        log = load_rig_log(path)
    assert "0.523599" in log.warnings[0]


def test_plausibility_findings_reach_the_fit(tmp_path):
    logs = []
    for k, d in enumerate((30.0, 90.0, 135.0)):
        df, _ = _synthetic(direction_deg=d)
        _, flipped = _synthetic(frame=np.diag([1.0, -1.0, -1.0]))
        path = write_rig_log(tmp_path / f"r{k}.csv", df, flipped, float_format="%.17g")
        with pytest.warns(RigLogPlausibilityWarning):
            logs.append(load_rig_log(path))
    fit = fit_friction_table(sliding_table(logs))
    assert [w.split(":")[0] for w in fit.warnings] == ["r0.csv", "r1.csv", "r2.csv"]


# -- round trip ---------------------------------------------------------------------------------
def test_a_long_log_round_trips_through_write_and_load(tmp_path):
    # Before: %.4g wrote 1000.02 s as 1000, two samples got the same time and the loader
    # rejected the writer's own file ("time must increase strictly").
    df, meta = _synthetic()
    df = pd.concat([df.assign(time_s=df["time_s"] + 1000.0 * k) for k in range(3)])
    df.loc[df.index[: len(df) // 3], "phase"] = df["phase"].iloc[: len(df) // 3]
    assert df["time_s"].max() > 2000.0
    df = df.reset_index(drop=True)
    exact = _quiet_load(write_rig_log(tmp_path / "long.csv", df, meta))  # default: exact
    pd.testing.assert_frame_equal(exact.data[list(RIG_LOG_COLUMNS)], df[list(RIG_LOG_COLUMNS)])
    rounded = _quiet_load(write_rig_log(tmp_path / "small.csv", df, meta, float_format="%.4g"))
    np.testing.assert_allclose(rounded.data["time_s"], df["time_s"], rtol=1e-12, atol=0)
    for col in ("normal_filtered_N", "ft_fx_N", "ft_fz_N"):
        np.testing.assert_allclose(rounded.data[col], df[col], rtol=5e-4, atol=1e-12)


# -- parser errors ------------------------------------------------------------------------------
def test_a_row_with_too_many_fields_names_the_file_and_line(good_log):
    # Before: a raw pandas ParserError ("Error tokenizing data. C error: ...").
    lines = good_log.read_text().splitlines(True)
    h = _n_header(good_log)
    lines[h + 30] = lines[h + 30].rstrip("\n") + ",7\n"
    good_log.write_text("".join(lines))
    with pytest.raises(RigLogError, match="expected 12 comma-separated fields") as info:
        load_rig_log(good_log)
    assert info.value.line == h + 31 and f"line {h + 31}" in str(info.value)


@pytest.mark.parametrize("where", ["header", "data"])
def test_a_byte_that_is_not_utf8_names_the_file_and_line(good_log, where):
    # Before: a raw UnicodeDecodeError from read_log_header or pandas.
    data = good_log.read_bytes().splitlines(True)
    k = 1 if where == "header" else _n_header(good_log) + 5
    data[k] = data[k].replace(b"e", b"\xe9", 1) if where == "header" else b"0.1\xb0," + data[k]
    good_log.write_bytes(b"".join(data))
    for reader in (load_rig_log, shared_read_log_header):  # the failure logs share the reader
        with pytest.raises(RigLogError, match="not UTF-8") as info:
            reader(good_log)
            load_rig_log(good_log)
        assert info.value.line == k + 1 and good_log.name in str(info.value)


def test_a_utf8_byte_order_mark_is_read(good_log):
    good_log.write_bytes(b"\xef\xbb\xbf" + good_log.read_bytes())  # as Excel saves UTF-8
    assert _quiet_load(good_log).material == "test"


def test_a_column_given_twice_is_refused(good_log):
    text = good_log.read_text().replace(",phase\n", ",ft_fx_N\n", 1)
    good_log.write_text(text)
    with pytest.raises(RigLogError, match="'ft_fx_N' appears more than once"):
        load_rig_log(good_log)


def test_the_shipped_logs_load_without_warnings(shipped_rig_logs_read):
    # read once a session (tests/conftest.py), every warning recorded: what strict=True under
    # warnings-as-errors refused is a finding (lg.warnings) or a recorded warning
    logs, caught = shipped_rig_logs_read
    assert [str(w.message) for w in caught] == []
    assert len(logs) == 45 and all(lg.warnings == () for lg in logs)


@pytest.mark.parametrize("fault", ["ragged", "not utf-8"])
def test_the_failure_log_loader_names_the_file_and_line_too(tmp_path, fault):
    # The failure logs share the reader (fracgrasp.core.logfiles): no raw pandas or unicode error.
    from fracgrasp.core.paths import DATA
    from fracgrasp.experiment.failurelogs import load_failure_log

    shipped = DATA / "experiment_logs" / "fig10a_steel_simulated.csv"
    lines = shipped.read_bytes().splitlines(True)
    k = _n_header(shipped) + 7  # the 7th sample
    lines[k] = lines[k].rstrip(b"\n") + b",1\n" if fault == "ragged" else b"\xff" + lines[k]
    path = tmp_path / shipped.name
    path.write_bytes(b"".join(lines))
    with pytest.raises(RigLogError) as info:
        load_failure_log(path)
    assert info.value.line == k + 1 and f"{path}: line {k + 1}" in str(info.value)


def test_a_log_saved_with_windows_line_endings_reads_the_same(good_log):
    plain = _quiet_load(good_log)
    good_log.write_bytes(good_log.read_bytes().replace(b"\n", b"\r\n"))
    crlf = _quiet_load(good_log)
    assert crlf.metadata == plain.metadata
    pd.testing.assert_frame_equal(crlf.data, plain.data)
