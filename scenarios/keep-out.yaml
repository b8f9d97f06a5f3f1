# A keep-out zone across the straight line to the recovery point, 30 m north of it, and a
# keep-out circle off the path. The controller is given both as its fence (uploaded by the
# mission protocol before arming); it reports the breach (FENCE BREACH) but does not avoid the
# zone (no route planner yet), and the plant counts the collision.
#   homing-sitl --spawn-controller --scenario scenarios/keep-out.yaml
schema: homing-sitl-scenario/1
name: keep-out
description: a keep-out square on the way home from 30 m north, a keep-out circle beside it
x0: [30.0, 0.0, 3.14159265, 0.0, 0.0, 0.0]
target: [0.0, 0.0]
duration: 300
lambda: 0.05
obstacles:
  frame: local
  polygons:
    - inclusion: false
      vertices: [[17, -3], [17, 3], [23, 3], [23, -3]]
  circles:
    - {inclusion: false, centre: [15, 25], radius: 6}
