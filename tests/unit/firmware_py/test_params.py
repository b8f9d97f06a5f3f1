"""Parameters (declarations, validation, persistence) and the service configuration."""

from __future__ import annotations

import math
import os
import struct

import pytest
from repo import ROOT

from firmware_py import params as P
from firmware_py.coefficients import default_table_path, load_table
from firmware_py.geo import DEFAULT_ORIGIN
from firmware_py.law_selector import param_fixups
from firmware_py.service.config import (
    DEFAULT_GCS_SYSIDS,
    ConfigError,
    build,
    parse_udp_url,
    read,
    state_file,
)
from firmware_py.service.param_registry import registry

TABLE = load_table(default_table_path())
REQUIRED = {"FTC_LAMBDA", "FTC_FAIL_SIDE", "FTC_HOME_X", "FTC_HOME_Y", "FTC_SAT_MIN", "FTC_SAT_MAX",
            "FTC_RATE_HZ", "FTC_NAV_TOUT", "FTC_ARRIVE_R", "FTC_TF", "FTC_HOLD_EN", "FTC_RESUME"}


def f32(x: float) -> float:
    return struct.unpack("<f", struct.pack("<f", x))[0]


def store(**defaults) -> P.ParamStore:
    return P.ParamStore(registry(), param_fixups(TABLE), defaults)


def test_registry_declares_every_parameter_once_with_metadata():
    defs = registry()
    names = [d.name for d in defs]
    assert REQUIRED <= set(names)
    assert len(names) == len(set(names))
    for d in defs:
        assert len(d.name) <= 16 and d.description and d.min <= d.default <= d.max
        assert d.type in (P.FLOAT, P.INT)


def test_defaults():
    s = store()
    assert s["FTC_LAMBDA"] == -1.0 and s["FTC_FAIL_SIDE"] == 1 and isinstance(s["FTC_FAIL_SIDE"], int)
    assert (s["FTC_SAT_MIN"], s["FTC_SAT_MAX"]) == (-60.0, 60.0)
    assert (s["FTC_RATE_HZ"], s["FTC_NAV_TOUT"], s["FTC_ARRIVE_R"], s["FTC_TF"]) == (10, 1.0, 3.0, 1600.0)
    assert (s["FTC_HOLD_EN"], s["FTC_HOLD_REL"], s["FTC_RESUME"]) == (1, 6.0, 1)  # hold saves energy: on


@pytest.mark.parametrize("name, value", [
    ("FTC_FAIL_SIDE", 3), ("FTC_FAIL_SIDE", 1.5), ("FTC_FAIL_SIDE", 0),
    ("FTC_RATE_HZ", 0), ("FTC_RATE_HZ", 51), ("FTC_NAV_TOUT", 0.0), ("FTC_NAV_TOUT", math.nan),
    ("FTC_HOME_X", math.inf), ("FTC_HOME_Y", 2e6), ("FTC_SAT_MAX", 101.0), ("FTC_SAT_MIN", -100.5),
    ("FTC_LAMBDA", 0.33), ("FTC_LAMBDA", 0.0), ("FTC_LAMBDA", -0.5), ("FTC_HOLD_EN", 2),
    ("FTC_SAT_MIN", 60.0), ("FTC_SAT_MAX", -60.0), ("FTC_TF", True),
])
def test_bad_values_are_rejected_and_leave_the_store_unchanged(name, value):
    s = store()
    before = dict(s.values)
    with pytest.raises(P.ParamError) as error:
        s.set(name, value)
    assert name in str(error.value) and "\n" not in str(error.value)
    assert s.values == before


def test_unknown_parameter():
    with pytest.raises(P.ParamError, match="unknown parameter 'FTC_NOPE'"):
        store().set("FTC_NOPE", 1.0)


def test_float32_lambda_from_a_ground_station_snaps_to_the_table_row():
    s = store()
    for lam in TABLE.lambdas:
        assert s.set("FTC_LAMBDA", f32(lam)) == lam  # exact row value, so table.row() finds it
        TABLE.row(s["FTC_LAMBDA"])
    assert s.set("FTC_LAMBDA", -1.0) == -1.0


def test_saturation_limits_must_stay_ordered_across_changes():
    s = store()
    s.set("FTC_SAT_MAX", 80.0)
    s.set("FTC_SAT_MIN", 70.0)
    with pytest.raises(P.ParamError, match="FTC_SAT_MIN"):
        s.set("FTC_SAT_MAX", 70.0)
    assert (s["FTC_SAT_MIN"], s["FTC_SAT_MAX"]) == (70.0, 80.0)


def test_int_parameters_accept_integral_floats_as_sent_by_c_cast():
    s = store()
    assert s.set("FTC_FAIL_SIDE", 2.0) == 2 and isinstance(s["FTC_FAIL_SIDE"], int)


def test_defaults_from_config_and_their_validation():
    s = store(FTC_RATE_HZ=20, FTC_LAMBDA=0.05)
    assert s["FTC_RATE_HZ"] == 20 and s["FTC_LAMBDA"] == 0.05
    with pytest.raises(P.ParamError, match="FTC_RATE_HZ"):
        store(FTC_RATE_HZ=500)
    with pytest.raises(P.ParamError, match="unknown"):
        store(FTC_BOGUS=1)


def test_save_and_load_round_trip(tmp_path):
    path = tmp_path / "sub" / "params.yaml"
    s = store()
    s.set("FTC_HOME_X", f32(12.3))
    s.set("FTC_FAIL_SIDE", 2)
    s.set("FTC_LAMBDA", f32(0.95))
    P.save(s, path)
    assert [p.name for p in path.parent.iterdir()] == ["params.yaml"]  # no temp file left behind
    t = store()
    assert P.load_into(t, path) is True
    assert t.values == s.values
    assert isinstance(t["FTC_FAIL_SIDE"], int)
    # Only what differs from the defaults in force is stored: a later default applies to the rest.
    assert "FTC_RATE_HZ" not in path.read_text()
    u = store(FTC_RATE_HZ=25)
    P.load_into(u, path)
    assert u["FTC_RATE_HZ"] == 25 and u["FTC_HOME_X"] == f32(12.3)
    P.save(store(), path)
    assert P.load_into(store(), path) is True and "values: {}" in path.read_text()


def test_missing_file_means_defaults(tmp_path):
    s = store()
    assert P.load_into(s, tmp_path / "none.yaml") is False
    assert s.values == store().values


@pytest.mark.parametrize("text, match", [
    ("schema: homing-controller-params/1\nvalues: {FTC_HOME_X: [1\n", "not valid YAML"),
    ("schema: other\nvalues: {}\n", "schema"),
    ("schema: homing-controller-params/1\nvalues: {FTC_NOPE: 1}\n", "unknown parameter"),
    ("schema: homing-controller-params/1\nvalues: {FTC_RATE_HZ: 99}\n", "FTC_RATE_HZ"),
    ("schema: homing-controller-params/1\nvalues: {FTC_LAMBDA: 0.42}\n", "FTC_LAMBDA"),
    ("schema: homing-controller-params/1\nvalues: [1, 2]\n", "values"),
    ("schema: homing-controller-params/1\nextra: 1\n", "extra"),
])
def test_corrupt_parameter_file_is_one_clear_line(tmp_path, text, match):
    path = tmp_path / "params.yaml"
    path.write_text(text)
    with pytest.raises(P.ParamError, match=match) as error:
        P.load_into(store(), path)
    assert str(path) in str(error.value) and "\n" not in str(error.value)


def test_write_atomic_replaces_whole_file(tmp_path):
    path = tmp_path / "f.txt"
    P.write_atomic(path, "old\n")
    P.write_atomic(path, "new\n")
    assert path.read_text() == "new\n" and os.listdir(tmp_path) == ["f.txt"]


def mode_of(path) -> int:
    return path.stat().st_mode & 0o777


def test_write_atomic_keeps_the_mode_it_replaces_and_gives_new_files_the_umasks(tmp_path):
    """mkstemp's temporaries are 0600: renamed into place, every table and parameter file the
    tools wrote became private, and a file made readable for others lost it at the next write."""
    umask = os.umask(0o022)
    try:
        path = tmp_path / "table.yaml"
        P.write_atomic(path, "a\n")
        assert mode_of(path) == 0o644
        path.chmod(0o664)
        P.write_atomic(path, "b\n")
        assert mode_of(path) == 0o664 and path.read_text() == "b\n"
        private = tmp_path / "params.signing.yaml"
        P.write_atomic(private, "c\n", private=True)
        assert mode_of(private) == 0o600
        os.umask(0o077)
        P.write_atomic(tmp_path / "tight.yaml", "d\n")
        assert mode_of(tmp_path / "tight.yaml") == 0o600
    finally:
        os.umask(umask)


def test_write_atomic_writes_through_a_symlink(tmp_path):
    """The link stays a link and its target gets the new content (a symlinked parameter file was
    replaced by a regular file at the first save, and its target never updated)."""
    target = tmp_path / "real" / "params.yaml"
    target.parent.mkdir()
    target.write_text("old\n")
    link = tmp_path / "params.yaml"
    link.symlink_to(target)
    P.write_atomic(link, "new\n")
    assert link.is_symlink() and target.read_text() == "new\n"
    assert os.listdir(tmp_path / "real") == ["params.yaml"]
    stale = target.with_name(f"{P.TEMP_PREFIX}params.yaml.k1ll3d")
    stale.write_text("half")
    assert P.remove_stale_temporaries(link) == [stale]


def test_stale_temporaries_of_an_interrupted_write_are_removed(tmp_path):
    path = tmp_path / "params.yaml"
    P.write_atomic(path, "kept\n")
    stale = [tmp_path / f"{P.TEMP_PREFIX}params.yaml.{suffix}" for suffix in ("a1b2c3d4", "zz")]
    for p in stale:
        p.write_text("half a fi")
    others = [tmp_path / "params.state.yaml", tmp_path / f"{P.TEMP_PREFIX}params.state.yaml.x1"]
    for p in others:
        p.write_text("x\n")
    assert sorted(P.remove_stale_temporaries(path)) == sorted(stale)
    assert path.read_text() == "kept\n" and all(p.exists() for p in others)  # another file's are its own
    assert P.remove_stale_temporaries(path) == []


# --- configuration --------------------------------------------------------

def test_config_defaults(monkeypatch, tmp_path):
    monkeypatch.setenv("STATE_DIRECTORY", str(tmp_path / "state"))
    c = build(None, {})
    assert (c.plant, c.gcs, c.sysid, c.lockstep) == ("udpin:127.0.0.1:4560", "udpout:127.0.0.1:14550", 1, False)
    assert 255 in c.gcs_sysids and c.gcs_sysids == DEFAULT_GCS_SYSIDS == tuple(range(245, 256))
    assert c.param_file == tmp_path / "state" / "params.yaml"
    assert state_file(c.param_file) == tmp_path / "state" / "params.state.yaml"
    assert c.origin == DEFAULT_ORIGIN and c.default_lambda == 0.5 and c.coefficients is None


def test_config_file_and_cli_precedence(tmp_path):
    cfg = tmp_path / "c.yaml"
    cfg.write_text("plant: udpin:0.0.0.0:5000\ngcs: udpout:10.0.0.2:14550\nlockstep: true\nsysid: 7\n"
                   "param_file: p/params.yaml\ncoefficients: t.yaml\ngcs_sysids: [255]\n"
                   "origin: {lat_deg: 40.0, lon_deg: -8.0}\nparam_defaults: {FTC_RATE_HZ: 20}\n")
    c = build(cfg, {"plant": "udpin:127.0.0.1:6000", "lockstep": None, "sysid": None})
    assert c.plant == "udpin:127.0.0.1:6000" and c.gcs == "udpout:10.0.0.2:14550"
    assert c.lockstep is True and c.sysid == 7 and c.gcs_sysids == (255,)
    assert c.param_file == tmp_path / "p" / "params.yaml" and c.coefficients == tmp_path / "t.yaml"
    assert c.origin.lat_deg == 40.0 and c.origin.alt_m == 0.0 and c.param_defaults == {"FTC_RATE_HZ": 20}


@pytest.mark.parametrize("text, field", [
    ("rate: 10\n", "rate"),
    ("plant: tcp:1.2.3.4:5\n", "plant"),
    ("sysid: 0\n", "sysid"),
    ("gcs_sysids: [255, 300]\n", "gcs_sysids"),
    ("default_lambda: 1.5\n", "default_lambda"),
    ("origin: {lat_deg: 95, lon_deg: 0}\n", "origin"),
    ("origin: {lat_deg: .nan, lon_deg: 0}\n", "origin.lat_deg"),
    ("lockstep: yes please\n", "lockstep"),
    ("- a\n- b\n", "top level"),
    ("plant: [\n", "line"),
])
def test_bad_config_names_file_and_field(tmp_path, text, field):
    cfg = tmp_path / "c.yaml"
    cfg.write_text(text)
    with pytest.raises(ConfigError) as error:
        build(cfg, {})
    message = str(error.value)
    assert message.startswith(f"{cfg}: {field}") and "\n" not in message


def test_our_sysid_cannot_be_a_ground_station(tmp_path):
    with pytest.raises(ConfigError, match="gcs_sysids"):
        build(None, {"sysid": 255})


def test_parse_udp_url():
    assert parse_udp_url("udpin:0.0.0.0:14550") == ("in", "0.0.0.0", 14550)
    assert parse_udp_url("udp:127.0.0.1:1") == ("in", "127.0.0.1", 1)
    assert parse_udp_url("udpout:localhost:14550") == ("out", "localhost", 14550)
    for bad in ("udpin:127.0.0.1", "serial:/dev/ttyS0:57600", "udpout:h:0", "udpout::5"):
        with pytest.raises(ValueError):
            parse_udp_url(bad)


def test_example_config_in_deploy_is_valid():
    example = ROOT / "deploy" / "config.example.yaml"
    values = read(example)
    assert values  # every key validated by read()
    s = store(**values.get("param_defaults", {}))
    assert s["FTC_RATE_HZ"] >= 1


def test_systemd_unit_is_notify_with_a_watchdog_a_healthy_loop_never_trips():
    from firmware_py.service.sd_notify import PING_SHARE
    from firmware_py.service.startup import SERVICE_RESULT_FILE
    from firmware_py.timing import PARAMS as TIMING_PARAMS

    unit = (ROOT / "deploy" / "homing-controller.service").read_text()
    lines = [line.strip() for line in unit.splitlines() if line.strip() and not line.startswith("#")]
    assert "Type=notify" in lines and "NotifyAccess=main" in lines  # the helper it forks never speaks for it
    watchdog_s = float(next(line for line in lines if line.startswith("WatchdogSec=")).split("=")[1].rstrip("s"))
    # a ping is asked for at the end of each control step, the slowest every 1/FTC_RATE_HZ's minimum: the
    # longest gap of a healthy loop leaves at least a second before the kill
    slowest_step = 1.0 / next(d for d in TIMING_PARAMS if d.name == "FTC_RATE_HZ").min
    assert watchdog_s * PING_SHARE + slowest_step + 1.0 <= watchdog_s
    stop_post = [line for line in lines if line.startswith("ExecStopPost=")]
    assert len(stop_post) == 1 and "$$SERVICE_RESULT" in stop_post[0]
    assert f"$$RUNTIME_DIRECTORY/{SERVICE_RESULT_FILE}" in stop_post[0]
    assert "RuntimeDirectoryPreserve=restart" in lines  # the record outlives the restart it is for
    assert "Restart=always" in lines


def test_systemd_unit_runs_unprivileged_and_logs_to_stdout(tmp_path):
    import shutil
    import subprocess

    unit = (ROOT / "deploy" / "homing-controller.service").read_text()
    lines = [line.strip() for line in unit.splitlines() if line.strip() and not line.startswith("#")]
    assert "DynamicUser=yes" in lines and not any(line.startswith("User=root") for line in lines)
    assert any(line.startswith("ExecStart=") and "homing-controller" in line for line in lines)
    assert "StandardOutput=journal" in lines and "KillSignal=SIGTERM" in lines
    assert "StateDirectory=homing-controller" in lines  # -> $STATE_DIRECTORY/params.yaml
    analyze = shutil.which("systemd-analyze")
    if analyze:  # the unit parses (with a stand-in for the not-installed executable)
        copy = tmp_path / "homing-controller.service"
        copy.write_text(unit.replace("ExecStart=/opt/homing-controller/bin/homing-controller", "ExecStart=/bin/true"))
        result = subprocess.run([analyze, "verify", str(copy)], capture_output=True, text=True, timeout=60)
        assert result.returncode == 0, result.stderr
