"""The onboard service's runtime: the entry point, the start-up (config, files, parameters), the
loops that wire the controller core to its links, the rollout helper process. The core and the
libraries it flies are firmware_py's; the MAVLink adapter is firmware_py.mavlink."""
