"""Start-up's reading of what the last run left: the record of how systemd says it ended."""

from __future__ import annotations

import os

from firmware_py.service.startup import SERVICE_RESULT_FILE, last_service_result


def test_the_record_of_how_the_last_run_ended_is_read_once(tmp_path):
    record = tmp_path / SERVICE_RESULT_FILE
    record.write_text("watchdog\n")
    env = {"RUNTIME_DIRECTORY": f"{tmp_path}:/run/other"}  # systemd lists several folders with ':'
    assert last_service_result(env) == "watchdog"
    assert not record.exists()  # it speaks of one run: the next start does not find it
    assert last_service_result(env) is None


def test_no_record_or_an_unusable_one_is_no_result(tmp_path, caplog):
    assert last_service_result({}) is None  # not under systemd
    assert last_service_result({"RUNTIME_DIRECTORY": str(tmp_path)}) is None  # the first start since boot
    record = tmp_path / SERVICE_RESULT_FILE
    for junk in ("", "watchdog\nsignal\n", "x" * 100):
        record.write_text(junk)
        assert last_service_result({"RUNTIME_DIRECTORY": str(tmp_path)}) is None
        assert not record.exists()
    os.mkfifo(record)  # never waited on
    assert last_service_result({"RUNTIME_DIRECTORY": str(tmp_path)}) is None
    assert not record.exists() and "unreadable" in caplog.text

