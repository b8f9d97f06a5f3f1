"""Bad configuration: missing, truncated or wrong-typed config,
coefficient and parameter files, signing keys that are unusable, ports in use. Each
must end the service with one clear line on stderr and a non-zero exit (2 for a file,
1 for a port), and not a single datagram sent: no thruster command, nothing at all.
"""

from __future__ import annotations

import os
import socket
import subprocess
import sys

import pytest
from helpers_files import LAUGHS
from helpers_mavlink import ROOT, free_udp_port

from firmware_py.coefficients import default_table_path

pytestmark = pytest.mark.sitl

TABLE_TEXT = default_table_path().read_text()


class Listener:
    """A UDP socket the service would send to (plant or GCS side): must hear nothing."""

    def __init__(self, port: int | None = None) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", port or 0))
        self.sock.settimeout(0.01)  # loopback delivery is immediate: anything sent before exit is queued
        self.port = self.sock.getsockname()[1]

    def heard(self) -> bytes | None:
        try:
            return self.sock.recv(65536)
        except OSError:
            return None

    def close(self) -> None:
        self.sock.close()


def refuse(args: list[str], plant: str | None = None, gcs: str | None = None,
           process: bool = False, timeout: float = 30.0) -> tuple[int, str]:
    """Run the service that must not start, in-process (service.main) or as its own process
    (that must be done within ``timeout`` s): (exit code, its one stderr line). Asserts that
    nothing was sent on either link."""
    import contextlib
    import io

    from firmware_py.service import run as service

    plant_ear, gcs_ear = Listener(), Listener()
    try:
        argv = ["--plant", plant or f"udpout:127.0.0.1:{plant_ear.port}",
                "--gcs", gcs or f"udpout:127.0.0.1:{gcs_ear.port}", *args]
        if process:
            proc = subprocess.run([sys.executable, "-m", "firmware_py", *argv], capture_output=True, text=True,
                                  timeout=timeout, cwd=str(ROOT), env=dict(os.environ, PYTHONPATH=str(ROOT)))
            code, err = proc.returncode, proc.stderr
        else:
            stderr = io.StringIO()
            with contextlib.redirect_stderr(stderr):
                code = service.main(argv)
            err = stderr.getvalue()
        lines = err.strip().splitlines()
        assert code != 0
        assert len(lines) == 1 and lines[0].startswith("homing-controller: "), err
        assert plant_ear.heard() is None, "something was sent on the plant link"
        assert gcs_ear.heard() is None, "something was sent on the GCS link"
        return code, lines[0]
    finally:
        plant_ear.close()
        gcs_ear.close()


@pytest.fixture
def params(tmp_path):
    return ["--param-file", str(tmp_path / "params.yaml")]


def config(tmp_path, text: str) -> list[str]:
    path = tmp_path / "config.yaml"
    path.write_text(text)
    return ["--config", str(path)]


CONFIGS = [
    ("missing", None, "cannot read"),
    ("empty-mapping-truncated", "param_defaults: {FTC_RATE_HZ: 10\n", "not valid YAML"),
    ("cut-mid-key", "origin: {lat_deg: 38.69, lon_d", "not valid YAML"),
    ("top-level-list", "- plant\n- gcs\n", "top level"),
    ("sysid-string", "sysid: one\n", "sysid"),
    ("sysid-zero", "sysid: 0\n", "sysid"),
    ("sysid-bool", "sysid: true\n", "sysid"),
    ("plant-number", "plant: 4560\n", "plant"),
    ("gcs-bad-port", "gcs: udpout:127.0.0.1:99999\n", "gcs"),
    ("gcs-sysids-scalar", "gcs_sysids: 255\n", "gcs_sysids"),
    ("gcs-sysids-own", "gcs_sysids: [1, 255]\n", "own sysid"),
    ("lockstep-string", "lockstep: 'yes'\n", "lockstep"),
    ("origin-list", "origin: [38.7, -9.2]\n", "origin"),
    ("origin-nan", "origin: {lat_deg: .nan, lon_deg: -9.2}\n", "origin.lat_deg"),
    ("lambda-string", "default_lambda: half\n", "default_lambda"),
    ("lambda-not-a-row", "default_lambda: 0.42\n", "default_lambda"),
    ("lambda-nearly-1", "default_lambda: 0.9999999\n", "default_lambda 0.9999999 is not a row"),  # was "1"
    ("param-defaults-list", "param_defaults: [FTC_RATE_HZ]\n", "param_defaults"),
    ("param-defaults-string", "param_defaults: {FTC_RATE_HZ: fast}\n", "FTC_RATE_HZ"),
    ("param-defaults-unknown", "param_defaults: {FTC_WARP: 9}\n", "FTC_WARP"),
    ("param-defaults-range", "param_defaults: {FTC_SAT_MAX: 900}\n", "FTC_SAT_MAX"),
    ("coefficients-number", "coefficients: 5\n", "coefficients"),
    ("unknown-key", "rate: 10\n", "rate: unknown key"),
    ("log-level", "log_level: LOUD\n", "log_level"),
    ("signing-key-number", "signing_key: 32\n", "signing_key"),
    ("vehicle-number", "vehicle: 5\n", "vehicle: expected a packaged vehicle"),
    ("vehicle-unknown", "vehicle: submarine\n", "vehicle:"),
    ("vehicle-missing-file", "vehicle: ./nope.yaml\n", "nope.yaml"),
    ("vehicle-bad-file", "vehicle: /dev/null\n", "vehicle:"),
]


@pytest.mark.parametrize("name, text, expect", CONFIGS, ids=[c[0] for c in CONFIGS])
def test_bad_config_file(tmp_path, params, name, text, expect):
    args = ["--config", str(tmp_path / "nope.yaml")] if text is None else config(tmp_path, text)
    code, line = refuse([*args, *params])
    assert code == 2 and expect in line, line


def table(tmp_path, text: str) -> list[str]:
    path = tmp_path / "table.yaml"
    path.write_text(text)
    return config(tmp_path, f"coefficients: {path}\n")


TABLES = [
    ("missing", None, "cannot read"),
    ("empty", "", "table.yaml"),
    ("truncated-half", TABLE_TEXT[:len(TABLE_TEXT) // 2], "table.yaml"),
    ("truncated-mid-row", TABLE_TEXT[:TABLE_TEXT.index("theta:") + 12], "table.yaml"),
    ("theta-strings", TABLE_TEXT.replace("theta: [100.53,", "theta: [abc,", 1), "theta"),
    ("theta-nan", TABLE_TEXT.replace("theta: [100.53,", "theta: [.nan,", 1), "theta[0]"),
    ("order-string", TABLE_TEXT.replace("series_order: 5", "series_order: five", 1), "series_order"),
    ("rows-mapping", "schema: homing-coefficients/1\nname: x\nrows: {a: 1}\n", "table.yaml"),
    ("binary", "\x00\x01\x02\xff", "table.yaml"),
]


@pytest.mark.parametrize("name, text, expect", TABLES, ids=[c[0] for c in TABLES])
def test_bad_coefficient_file(tmp_path, params, name, text, expect):
    if text is None:
        args = config(tmp_path, f"coefficients: {tmp_path / 'missing.yaml'}\n")
    else:
        args = table(tmp_path, text)
    code, line = refuse([*args, *params])
    assert code == 2 and expect in line, line


PARAM_FILES = [
    ("truncated", "schema: homing-controller-params/1\nvalues: {FTC_HOME_X: 1", "not valid YAML"),
    ("no-schema", "values: {FTC_HOME_X: 1.0}\n", "schema"),
    ("values-list", "schema: homing-controller-params/1\nvalues: [1, 2]\n", "values"),
    ("value-string", "schema: homing-controller-params/1\nvalues: {FTC_HOME_X: far}\n", "FTC_HOME_X"),
    ("value-range", "schema: homing-controller-params/1\nvalues: {FTC_FAIL_SIDE: 3}\n", "FTC_FAIL_SIDE"),
    ("sign-plant-without-key", "schema: homing-controller-params/1\nvalues: {FTC_SIGN_PLANT: 1}\n",
     "needs a signing key"),
]


@pytest.mark.parametrize("name, text, expect", PARAM_FILES, ids=[c[0] for c in PARAM_FILES])
def test_bad_parameter_file(tmp_path, name, text, expect):
    path = tmp_path / "params.yaml"
    path.write_text(text)
    code, line = refuse(["--param-file", str(path)])
    assert code == 2 and expect in line, line


KEYS = [
    ("empty", b"", 0o600, "exactly 32 bytes, got 0"),
    ("short", os.urandom(31), 0o600, "exactly 32 bytes, got 31"),
    ("long", os.urandom(64), 0o600, "exactly 32 bytes, got more"),
    ("hex-text", os.urandom(32).hex().encode(), 0o600, "exactly 32 bytes, got more"),
    ("group-readable", os.urandom(32), 0o640, "group or others"),
    ("world-readable", os.urandom(32), 0o644, "group or others"),
    ("all-zero", bytes(32), 0o600, "all zeros"),
]


@pytest.mark.parametrize("name, content, mode, expect", KEYS, ids=[k[0] for k in KEYS])
def test_bad_signing_key(tmp_path, params, name, content, mode, expect):
    key = tmp_path / "signing.key"
    key.write_bytes(content)
    key.chmod(mode)
    code, line = refuse(["--signing-key", str(key), *params])
    assert code == 2 and expect in line, line


def test_as_a_process_too(tmp_path, params):
    """The same from the command line: a missing config, a truncated table, a short key."""
    code, line = refuse(["--config", str(tmp_path / "nope.yaml"), *params], process=True)
    assert code == 2 and "cannot read" in line, line
    code, line = refuse([*table(tmp_path, TABLE_TEXT[:len(TABLE_TEXT) // 3]), *params], process=True)
    assert code == 2 and "table.yaml" in line, line
    key = tmp_path / "short.key"
    key.write_bytes(os.urandom(16))
    key.chmod(0o600)
    code, line = refuse(["--signing-key", str(key), *params], process=True)
    assert code == 2 and "32 bytes" in line, line


def test_missing_signing_key_and_a_directory(tmp_path, params):
    code, line = refuse(["--signing-key", str(tmp_path / "none.key"), *params])
    assert code == 2 and "cannot read signing key" in line, line
    code, line = refuse(["--signing-key", str(tmp_path), *params])
    assert code == 2 and "signing key" in line, line


@pytest.mark.parametrize("which", ["plant", "gcs"])
def test_port_in_use(tmp_path, params, which):
    busy = Listener()  # someone else holds the port, and would hear anything sent to it
    try:
        url = f"udpin:127.0.0.1:{busy.port}"
        code, line = refuse(params, process=True, **{which: url})
        assert code == 1 and f"{which} link {url}" in line and "in use" in line, line
        assert busy.heard() is None
    finally:
        busy.close()


def test_bad_url_on_the_command_line(tmp_path, params):
    code, line = refuse(params, plant="tcp:127.0.0.1:4560")
    assert code == 2 and "--plant" in line, line
    code, line = refuse(params, gcs="udpout:127.0.0.1:0")
    assert code == 2 and "--gcs" in line, line
    code, line = refuse(params, gcs=f"udpout:no-such-host.invalid:{free_udp_port()}")
    assert code == 1 and "gcs link" in line, line


# --- hostile files ------------------------------------------

#: A few hundred bytes of nested YAML aliases that expand to 9**9 integers (a "billion laughs")
#: under a key the config knows, so that a validator that prints the value expands it.


@pytest.mark.parametrize("which", ["config", "param-file", "signing-key", "coefficients"])
def test_a_fifo_is_refused_at_once_not_waited_on(tmp_path, which):
    """open() of a FIFO blocks until a writer comes: the start must not hang on one."""
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    args = {"config": ["--config", str(fifo)], "param-file": ["--param-file", str(fifo)],
            "signing-key": ["--signing-key", str(fifo)],
            "coefficients": config(tmp_path, f"coefficients: {fifo}\n")}[which]
    if which != "param-file":
        args += ["--param-file", str(tmp_path / "params.yaml")]
    code, line = refuse(args, process=True, timeout=10)
    assert code == 2 and str(fifo) in line and "not a regular file (a FIFO)" in line, line


def test_a_yaml_bomb_is_refused_fast_without_expanding_it(tmp_path, params):
    assert len(LAUGHS) < 450
    code, line = refuse([*config(tmp_path, LAUGHS), *params], process=True, timeout=10)
    assert code == 2 and "config.yaml" in line and "aliases" in line, line
    assert len(line) < 300, line[:300]  # the message names the problem; it does not print the document


def test_a_yaml_bomb_in_the_parameter_file_is_refused_too(tmp_path):
    path = tmp_path / "params.yaml"
    path.write_text("schema: homing-controller-params/1\nvalues: {FTC_HOME_X: &x 1.0, FTC_HOME_Y: *x}\n")
    code, line = refuse(["--param-file", str(path)])
    assert code == 2 and str(path) in line and "aliases" in line, line


def test_a_config_that_is_not_utf8_names_the_file(tmp_path, params):
    path = tmp_path / "config.yaml"
    path.write_bytes(b"log_level: INFO\norigin: {lat_deg: 38.7, lon_deg: -9.2}  # Pedrou\xe7os\n")
    code, line = refuse(["--config", str(path), *params])
    assert code == 2 and str(path) in line and "UTF-8" in line, line


def test_a_file_too_large_to_be_a_config_is_refused(tmp_path, params):
    from firmware_py.yamlfile import MAX_FILE_BYTES

    path = tmp_path / "config.yaml"
    path.write_text("# padding\n" * (MAX_FILE_BYTES // 10 + 1))
    code, line = refuse(["--config", str(path), *params])
    assert code == 2 and str(path) in line and "larger than" in line, line


# --- the plant link off loopback ---------------------------

def test_an_unsigned_plant_link_off_loopback_is_refused(tmp_path, params):
    """Without FTC_SIGN_PLANT whoever speaks as the vehicle's sysid owns the plant link (a second
    process sending HEARTBEATs redirected every thruster command to itself): off loopback that is
    anyone on the network, so it takes a signed link or an explicit allow_unsigned_plant."""
    port = free_udp_port()
    code, line = refuse(params, plant=f"udpin:0.0.0.0:{port}")
    assert code == 2 and f"plant link udpin:0.0.0.0:{port}" in line and "allow_unsigned_plant" in line, line
    key = tmp_path / "signing.key"
    key.write_bytes(os.urandom(32))
    key.chmod(0o600)
    code, line = refuse([*params, "--signing-key", str(key)], plant=f"udpin:0.0.0.0:{port}")  # a key alone is not
    assert code == 2 and "FTC_SIGN_PLANT" in line, line
    config = tmp_path / "c.yaml"  # a config with param_defaults: still the plant link's fault, not the file's
    config.write_text("param_defaults: {FTC_RATE_HZ: 20}\n")
    code, line = refuse([*params, "--config", str(config)], plant=f"udpin:0.0.0.0:{port}")
    assert code == 2 and line.startswith(f"homing-controller: plant link udpin:0.0.0.0:{port}"), line


def test_a_plant_link_off_loopback_starts_signed_or_explicitly_allowed(tmp_path, params):
    from firmware_py.service import run as service

    plant = f"udpin:0.0.0.0:{free_udp_port()}"
    key = tmp_path / "signing.key"
    key.write_bytes(os.urandom(32))
    key.chmod(0o600)
    signed = config(tmp_path, "param_defaults: {FTC_SIGN_PLANT: 1}\n")
    _, core, _, _ = service.prepare(service.parse_args(["--plant", plant, "--signing-key", str(key), *signed, *params]))
    assert core.set_param("FTC_SIGN_PLANT", 0) is False  # nor can a PARAM_SET open it later
    assert core.params["FTC_SIGN_PLANT"] == 1 and "allow_unsigned_plant" in core.take_events()[-1].text
    allowed = config(tmp_path, "allow_unsigned_plant: true\n")
    configuration, core, _, _ = service.prepare(service.parse_args(["--plant", plant, *allowed, *params]))
    assert configuration.allow_unsigned_plant and core.params["FTC_SIGN_PLANT"] == 0
    for url in ("udpin:127.0.0.1:4560", "udpin:127.8.9.1:4560", "udpout:localhost:4560"):
        service.prepare(service.parse_args(["--plant", url, *params]))  # loopback: as before
