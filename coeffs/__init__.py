"""Coefficient tables of the homing law, shipped as package data.

``table_b8.yaml`` is the paper's Table B.8. Tables made by the design tool use
the same schema (see firmware_py.coefficients for the loader and validation).
"""

from pathlib import Path

DIRECTORY = Path(__file__).resolve().parent

#: The paper's Table B.8 (19 rows, N = 5, saturation +-60).
PAPER_TABLE = DIRECTORY / "table_b8.yaml"
