"""The faults and operator actions a SITL run injects, on simulated time: the spawned
controller killed (SIGKILL, a crash) and started again later (it resumes armed from its
state file, as under systemd), the ground station gone for good, parameters set over the
ground-station link mid-mission (--param-at), and a controller that died by itself
started again, as systemd would."""

from __future__ import annotations

from typing import Callable

from pymavlink.dialects.v20 import common as mavlink

from sim_bridge.sitl.controller_process import ControllerProcess
from sim_bridge.sitl.gcs_client import GcsClient


class FaultSchedule:
    def __init__(self, controller: ControllerProcess | None, gcs: GcsClient | None,
                 kill_at_s: float | None = None, kill_down_s: float = 2.0, gcs_loss_at_s: float | None = None,
                 say: Callable[[str], None] = lambda text: None,
                 param_changes: tuple[tuple[float, str, float], ...] = (), await_restart_s: float | None = None):
        self.controller = controller
        #: lockstep: wall s to wait for a restarted controller's HEARTBEAT before the next step (the
        #: simulated world waits for it, as for the first start); None (real time): the world goes on
        self.await_restart_s = await_restart_s
        self.gcs = gcs  # None once it is gone
        self.kill_at_s = kill_at_s if controller is not None else None
        self.kill_down_s = kill_down_s
        self.gcs_loss_at_s = gcs_loss_at_s
        self.say = say
        self.killed_at_s: float | None = None
        self.restarted = False
        self.restarts = 0
        self.crashes = 0
        self.gcs_lost_at_s: float | None = None
        self.params_after_restart: dict | None = None  # what the restarted controller holds, as it reports
        self.notes: list[str] = []
        self._beats_at_restart: int | None = None
        #: (t, name, value) PARAM_SETs still to send, in time order; each done is kept in ``params_set``
        self.param_changes = sorted(param_changes) if gcs is not None else []
        self.params_set: list[tuple[float, str, float]] = []

    def before_step(self, t_s: float) -> None:
        """Inject what is due at ``t_s``."""
        if self.kill_at_s is None and self.gcs_loss_at_s is None and not self.param_changes:
            return  # nothing scheduled (the lockstep's hot path)
        controller, gcs = self.controller, self.gcs
        while self.param_changes and gcs is not None and t_s >= self.param_changes[0][0]:
            _, name, value = self.param_changes.pop(0)
            got = gcs.set_param(name, value, mavlink.MAV_PARAM_TYPE_REAL32)  # SetupError if refused
            self.params_set.append((t_s, name, got))
            self.say(f"t {t_s:.1f} s: {name} = {got:g} (PARAM_SET)")
        if self.kill_at_s is not None:
            if self.killed_at_s is None and t_s >= self.kill_at_s:
                controller.kill()
                self.killed_at_s = t_s
                self.say(f"t {t_s:.1f} s: controller killed (SIGKILL)")
            elif self.killed_at_s is not None and not self.restarted and t_s >= self.kill_at_s + self.kill_down_s:
                if gcs is not None:
                    gcs.poll(0)  # the killed one's last heartbeats are not the new one's
                controller.start()
                self.restarted = True
                self.restarts += 1
                self._beats_at_restart = gcs.vehicle_heartbeats if gcs is not None else None
                self.say(f"t {t_s:.1f} s: controller started again")
                if self.await_restart_s is not None and gcs is not None:
                    # otherwise this step's ODOMETRY reaches no socket and its reply is waited for in vain
                    gcs.wait_heartbeat(self.await_restart_s, controller.alive, self._beats_at_restart)
        if self._beats_at_restart is not None and gcs is not None and gcs.vehicle_heartbeats > self._beats_at_restart:
            gcs.request_params()  # what the restarted controller holds
            self._beats_at_restart = None
            self.params_after_restart = gcs.params
        if self.gcs_loss_at_s is not None and gcs is not None and t_s >= self.gcs_loss_at_s:
            gcs.link.close()  # gone: no heartbeat, nothing read, ICMP errors for what is sent
            self.gcs, self.gcs_lost_at_s = None, t_s
            self.say(f"t {t_s:.1f} s: the ground station is gone")

    def restart_if_dead(self, t_s: float) -> None:
        """A controller that died by itself (not killed by us) is started again."""
        controller = self.controller
        if controller is None or (self.killed_at_s is not None and not self.restarted) or controller.alive():
            return
        self.crashes += 1
        self.notes.append(f"the controller died at t = {t_s:.1f} s (status {controller.proc.returncode}); "
                          "started again")
        gcs = self.gcs
        if gcs is not None:
            gcs.poll(0)
        beats = gcs.vehicle_heartbeats if gcs is not None else 0
        controller.start()
        if self.await_restart_s is not None and gcs is not None:
            gcs.wait_heartbeat(self.await_restart_s, controller.alive, beats)

    @property
    def down(self) -> bool:
        """Whether the controller is killed by this schedule and not yet started again (no reply can come)."""
        return self.killed_at_s is not None and not self.restarted
