"""Start-up of the homing-controller service: everything validated before any socket opens
(config, coefficient table, signing key, parameters with their cross-checks, the parameter
file and the persisted armed state), the persistence the controller core is given, and what
the last run left for this one (whether to resume homing, and whether systemd's watchdog ended
it). A defect is a StartupError with one line naming the file, the field and the value.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

from firmware_py import params as params_mod
from firmware_py.coefficients import (
    CoefficientFileError,
    default_table_path,
    load_table,
)
from firmware_py.controller import Controller
from firmware_py.fence import FenceError
from firmware_py.law_selector import param_fixups
from firmware_py.params import ParamError, ParamStore
from firmware_py.persistence import PARAMETERS, SIGNING, marker_parts
from firmware_py.plan_file import PlanError, load_plan, plan_to_json
from firmware_py.service.config import (
    ConfigError,
    build,
    fence_file,
    on_loopback,
    signing_state_file,
    state_file,
    unsaved_marker,
)
from firmware_py.service.param_registry import registry
from firmware_py.yamlfile import read_regular, read_yaml

log = logging.getLogger("homing-controller")

#: The file in the unit's RuntimeDirectory where its ExecStopPost writes how the last run ended
#: (systemd's $SERVICE_RESULT, which only ExecStop= and ExecStopPost= commands are given): "watchdog"
#: after the watchdog's kill. RuntimeDirectoryPreserve=restart keeps it for the restart.
SERVICE_RESULT_FILE = "service-result"
RESULT_BYTES = 64  # one word ("start-limit-hit" is the longest systemd writes)


@dataclass(frozen=True)
class Restart:
    """What the last run left for this start: resume homing (FTC_RESUME, the vehicle armed when it
    ended, nothing unsaved that homing would resume into), whether it was armed, and whether
    systemd's watchdog ended it (its control loop had stalled)."""

    resume: bool
    was_armed: bool = False
    by_watchdog: bool = False


class StartupError(Exception):
    def __init__(self, message: str, code: int) -> None:
        super().__init__(message)
        self.code = code


def rollout_models(vehicle: str | Path, config_path: str | None):
    """The battery policy's rollout models for the configured vehicle; StartupError (one line) if the
    vehicle cannot be loaded. The plant model is pure Python (firmware_py.model.rollout), imported here only."""
    from firmware_py.model.rollout import ServiceRollouts
    from firmware_py.model.vehicle import load_vehicle

    try:
        return ServiceRollouts(load_vehicle(vehicle))
    except ValueError as error:  # VehicleFileError and friends: one line naming the file and field
        raise StartupError(f"{config_path or 'config'}: vehicle: {error}", 2) from None


def rollout_planners():
    """The battery policy's planners for the service: rounds run by a helper process
    (firmware_py.service.rollout_helper), started now, once everything is validated (prepare). If it
    cannot start, the rounds run in the control step (a warning says so) and the helper is
    started again, with a backoff, at the rounds that follow."""
    from firmware_py.service.rollout_helper import (
        HelperError,
        HelperPlanners,
        RolloutHelper,
    )

    helper = RolloutHelper()
    try:
        helper.start()
    except HelperError as error:
        helper.close(force=True)
        helper.start_failed(str(error))
        log.warning("rollout helper unavailable (%s): the battery policy's rollouts run in the control step "
                    "until it can be started", error)
        helper.take_notice()  # said here, in the log, before the ground station is up
    return HelperPlanners(helper)


def unsaved_in_marker(marker: Path) -> str:
    """What the last run's restart marker says it did not save (its second line: firmware_py.persistence's
    MARKER_PARTS); "parameters" for a marker without one (written before the marker said which) or one
    that cannot be read."""
    try:
        lines = marker.read_text(encoding="utf-8", errors="replace").splitlines()
    except OSError:
        return PARAMETERS
    what = lines[1].strip() if len(lines) > 1 else ""
    return what if marker_parts(what) else PARAMETERS


def last_service_result(env: Mapping[str, str] | None = None) -> str | None:
    """How systemd says the last run of the unit ended, as its ExecStopPost recorded it in
    $RUNTIME_DIRECTORY (SERVICE_RESULT_FILE): "watchdog", "signal", "exit-code", "success", ...;
    None without a record (not under systemd, the first start since boot). The record is removed,
    so that it speaks of one run only (a record that cannot be removed is ignored: it may be stale)."""
    runtime = (os.environ if env is None else env).get("RUNTIME_DIRECTORY")
    if not runtime:
        return None
    path = Path(runtime.split(":")[0]) / SERVICE_RESULT_FILE
    try:
        data, _ = read_regular(path, max_bytes=RESULT_BYTES)
    except FileNotFoundError:
        return None
    except OSError as error:
        log.warning("%s: unreadable (%s): how the last run ended is unknown", path, error.strerror or error)
        data = b""
    try:
        os.unlink(path)
    except OSError as error:
        log.warning("%s: not removed (%s): how the last run ended is unknown", path, error.strerror or error)
        return None
    words = data.decode("ascii", "replace").split()
    return words[0] if len(words) == 1 and len(data) <= RESULT_BYTES else None


def read_armed_state(path: Path) -> bool | None:
    """The persisted armed flag: False for a missing file, None for an unreadable or bad one
    (logged; the service starts disarmed)."""
    try:
        document = read_yaml(path, ValueError, missing={"armed": False})
    except ValueError as error:
        log.warning("unreadable armed state: %s: starting disarmed", error)
        return None
    if not isinstance(document, dict) or not isinstance(document.get("armed"), bool):
        log.warning("%s: bad armed state: starting disarmed", path)
        return None
    return document["armed"]


def signing_fixup(have_key: bool):
    """FTC_SIGN_PLANT = 1 needs a signing key."""

    def fixup(values: dict[str, float]) -> dict[str, float]:
        if values.get("FTC_SIGN_PLANT") == 1 and not have_key:
            raise ParamError("FTC_SIGN_PLANT: 1 needs a signing key (signing_key / --signing-key)")
        return values

    return fixup


class PlantLinkExposed(ParamError):
    """FTC_SIGN_PLANT = 0 with the plant link off loopback (the plant link is at fault, not the file
    that happens to set a parameter)."""


def plant_link_fixup(exposed: bool):
    """FTC_SIGN_PLANT = 0 needs the plant link on loopback (or allow_unsigned_plant): on another
    interface, whoever speaks as our sysid would own the thruster commands."""

    def fixup(values: dict[str, float]) -> dict[str, float]:
        if exposed and values.get("FTC_SIGN_PLANT") != 1:
            raise PlantLinkExposed("FTC_SIGN_PLANT: 0 with the plant link off loopback: anyone there who speaks as "
                                   "the vehicle owns the thrusters; sign it (FTC_SIGN_PLANT 1 and a signing_key) or "
                                   "set allow_unsigned_plant: true")
        return values

    return fixup


def put_fence_in_force(core: Controller, plan_path: Path, deployed: Path | None, config_path: str | None) -> bool:
    """The fence and rally points kept beside the parameter file (the last upload), else the config's
    ``fence`` file, put in force in ``core``. A config file that cannot be used is a StartupError; a
    kept file that is damaged or no longer fits (the recovery point inside a zone) leaves no fence
    in force, said CRITICAL: returns False, and homing is not resumed into an unknown fence."""
    if os.path.lexists(plan_path):
        try:
            core.geofence.replace(load_plan(plan_path), core.status.home)
        except (ValueError, ArithmeticError) as error:  # PlanError, FenceError, and whatever else a damaged file is
            text = f"Fence not loaded ({error}): NO fence in force, homing not resumed; upload it again"
            core.emit("CRITICAL", text, audit=True)  # (logged with the other events, once the service runs)
            return False
        source = plan_path
    elif deployed is not None:
        try:
            core.geofence.replace(load_plan(deployed), core.status.home)
        except (PlanError, FenceError) as error:
            raise StartupError(f"{config_path or 'config'}: fence: {error}", 2) from None
        source = deployed
    else:
        return True
    plan = core.geofence.plan
    log.info("fence from %s: %d polygon(s), %d circle(s), %d rally point(s)", source, len(plan.fence.polygons),
             len(plan.fence.circles), len(plan.rally))
    return True


def prepare(args: argparse.Namespace):
    """Validate everything (config, coefficients, parameters, key); no socket is opened."""
    try:
        config = build(args.config, {"plant": args.plant, "gcs": args.gcs, "lockstep": args.lockstep,
                                     "sysid": args.sysid, "signing_key": args.signing_key,
                                     "param_file": args.param_file})
    except ConfigError as error:
        raise StartupError(str(error), 2) from None
    try:
        table = load_table(config.coefficients or default_table_path())
    except CoefficientFileError as error:
        raise StartupError(str(error), 2) from None
    key = None
    if config.signing_key is not None:
        from firmware_py.mavlink.signing import load_signing_key
        try:
            key = load_signing_key(str(config.signing_key))
        except ValueError as error:
            raise StartupError(str(error), 2) from None
    plant_fixup = plant_link_fixup(not (config.allow_unsigned_plant or on_loopback(config.plant)))
    try:
        store = ParamStore(registry(), [*param_fixups(table), signing_fixup(key is not None), plant_fixup],
                           config.param_defaults)
    except PlantLinkExposed as error:
        raise StartupError(f"plant link {config.plant}: {error}", 2) from None
    except ParamError as error:
        raise StartupError(f"{args.config or 'config'}: param_defaults: {error}", 2) from None
    try:
        params_mod.load_into(store, config.param_file)
        unwritable = params_mod.check_writable(config.param_file)
    except ParamError as error:
        raise StartupError(str(error), 2) from None
    if unwritable is not None:  # starts, says so; resuming needs the armed state to be saved first
        log.critical("parameters and armed state cannot be saved: %s", unwritable)
    try:
        plant_fixup(dict(store.values))
    except ParamError as error:
        raise StartupError(f"plant link {config.plant}: {error}", 2) from None
    armed_path = state_file(config.param_file)
    plan_path = fence_file(config.param_file)
    for path in (config.param_file, armed_path, signing_state_file(config.param_file), plan_path):
        for stale in params_mod.remove_stale_temporaries(path):
            log.info("%s: removed (left by an interrupted write)", stale)

    def persist_armed(armed: bool) -> None:
        """Write the armed state; OSError if it is not saved. A disarm that cannot be written
        removes the file instead (no file means disarmed, and a full disk can still unlink)."""
        try:
            params_mod.write_atomic(armed_path, f"armed: {'true' if armed else 'false'}\n")
        except OSError as failure:
            if armed:
                raise
            try:
                os.unlink(armed_path)
            except FileNotFoundError:
                pass
            except OSError:
                raise failure from None
            log.warning("%s: disarm not written (%s): the file is removed instead, which means disarmed",
                        armed_path, failure.strerror or failure)

    marker = unsaved_marker(config.runtime_dir, config.param_file)

    def mark_unsaved(what: str) -> None:
        """The restart marker of what is in force and not saved (parameters, the fence and rally points;
        "": none, the marker goes; OSError if it cannot be written). Its lines: the parameter file, what."""
        if what:
            marker.parent.mkdir(mode=0o700, parents=True, exist_ok=True)
            params_mod.write_atomic(marker, f"{config.param_file}\n{what}\n")
        else:
            try:
                os.unlink(marker)
            except FileNotFoundError:
                pass

    saved_armed = read_armed_state(armed_path)
    rollouts = rollout_models(config.vehicle, args.config)
    try:
        core = Controller(store, table, config.default_lambda, config.origin,
                          persist_params=lambda s: params_mod.save(s, config.param_file),
                          persist_armed=persist_armed, saved_armed=saved_armed, mark_unsaved=mark_unsaved,
                          persist_plan=lambda plan: params_mod.write_atomic(
                              plan_path, json.dumps(plan_to_json(plan), indent=1) + "\n"),
                          rollouts=rollouts)
    except ValueError as error:
        raise StartupError(f"{args.config or 'config'}: default_lambda: {error}", 2) from None
    by_watchdog = last_service_result() == "watchdog"
    resume = bool(store["FTC_RESUME"]) and saved_armed is True
    if not put_fence_in_force(core, plan_path, config.fence, args.config):
        resume = False
    if os.path.lexists(marker):  # the last run changed what it never saved, then ended
        parts = marker_parts(unsaved_in_marker(marker))
        if SIGNING in parts:  # (first: the marker written next names it too)
            core.persistence.signing_unsaved_before_restart()
        what = " and ".join(part for part in parts if part != SIGNING)
        if what:  # what homing would resume into
            log.critical("%s: %s changed before the restart were not saved%s", marker, what,
                         ": not resuming homing" if resume else "")
            core.unsaved_before_restart(was_armed=saved_armed is True, what=what)
            resume = False
    return config, core, key, Restart(resume, saved_armed is True, by_watchdog)
