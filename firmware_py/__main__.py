"""python -m firmware_py: the homing-controller service (firmware_py.service.entry takes the stop signals first)."""

import sys

from firmware_py.service.entry import main

sys.exit(main())
