"""python -m sim_bridge.design: homing-design. main() and the classes a checkpoint pickles live in
the package's modules, never in __main__, so a checkpoint written this way resumes with
homing-design --resume (and the other way round); the guard keeps spawned workers from running it."""

import sys

from sim_bridge.cli.design import main

if __name__ == "__main__":
    sys.exit(main())
