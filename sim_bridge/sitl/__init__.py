"""homing-sitl: the MEDUSA plant (firmware_py.model.plant) as a MAVLink endpoint for
the real homing-controller, over UDP, in lockstep or real time.

run.py (one run, its mission loop), cli.py (the command line), transport.py
(commands from the controller), impairments.py (what the links suffer),
faults.py (what the run injects), safety_monitor.py (the judge of every
command), gcs_client.py (the bridge as a ground station), controller_process.py
(the spawned controller), mavlink_io.py (MAVLink units, encoders, UDP links),
scenarios.py (scenario files), runlog.py (the run folder), report.py (summary).
"""
