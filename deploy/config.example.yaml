# homing-controller configuration (copy to /etc/homing-controller/config.yaml).
# Every key is optional; unknown keys are an error. Command-line flags override these.

# Link to the vehicle side (navigation + battery in, HIL_ACTUATOR_CONTROLS out). Off loopback it
# must be signed (signing_key below and param_defaults FTC_SIGN_PLANT: 1): unsigned, whoever speaks
# as our sysid there owns the thrusters, so the service refuses to start unless you say
# allow_unsigned_plant: true (a private, trusted interface only).
plant: udpin:127.0.0.1:4560
# Ground-station link (QGroundControl / MAVProxy listen on 14550).
gcs: udpout:127.0.0.1:14550
# Our MAVLink system id (the vehicle's); plant input is accepted only from this system.
sysid: 1
# Ground stations allowed to command us and change parameters.
gcs_sysids: [245, 246, 247, 248, 249, 250, 251, 252, 253, 254, 255]
# Real-time (false) or lockstep with a simulator (true).
lockstep: false

# Coefficient table (schema homing-coefficients/1); omit for the packaged Table B.8.
# coefficients: /etc/homing-controller/coefficients.yaml
# With FTC_LAMBDA = -1 (automatic) the battery policy chooses the row; this one is flown
# until it knows the energy left (and always, if the table has no predictions).
default_lambda: 0.5
# The vehicle model the battery policy's rollouts fly (every set, from where the vehicle is, to
# T_f): a packaged vehicle (paper, dsor) or the file of your identified vehicle.
vehicle: paper

# Persisted parameters (and the armed state next to them, params.state.yaml).
# Omit under systemd: $STATE_DIRECTORY/params.yaml (/var/lib/homing-controller).
# param_file: /var/lib/homing-controller/params.yaml
# Where the marker of parameters that could not be saved lives (a folder that outlives the process, not
# the boot). Omit under systemd: $RUNTIME_DIRECTORY (/run/homing-controller).
# runtime_dir: /run/homing-controller

# Geodetic origin of the local NED frame (GLOBAL_POSITION_INT, HOME_POSITION, GPS_GLOBAL_ORIGIN).
origin: {lat_deg: 38.6936, lon_deg: -9.2208, alt_m: 0.0}

# Defaults for parameters that are not in the parameter file yet.
param_defaults:
  FTC_RATE_HZ: 10
  FTC_NAV_TOUT: 1.0
  # Usable energy of the pack when full (J), for the battery policy; 0 = unknown.
  FTC_BATT_J: 0.0

# MAVLink 2 signing on the GCS link (32-byte secret, mode 0600). Under systemd use
# LoadCredential= and --signing-key %d/signing.key instead (see homing-controller.service).
# signing_key: /etc/homing-controller/signing.key

log_level: INFO
