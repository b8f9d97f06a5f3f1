"""python -m firmware_py: the homing-controller service."""

import sys

from firmware_py.service import main

sys.exit(main())
