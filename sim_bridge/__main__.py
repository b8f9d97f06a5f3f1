"""python -m sim_bridge: the homing-sitl console script (the MAVLink SITL plant)."""

import sys

from sim_bridge.cli.sitl import main

sys.exit(main())
