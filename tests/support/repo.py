"""Where the repository is, for the tests wherever they live under tests/."""

from pathlib import Path

#: The repository's root (the folder holding firmware_py/, sim_bridge/, docs/, ...).
ROOT = Path(__file__).resolve().parents[2]
