"""Table 6 (the paper's DSOR-ISR simulator runs) against our model: the `dsor` vehicle's
published values close most of the `paper` vehicle's gap (scripts/table6.py prints the table)."""

from __future__ import annotations

import importlib.util

from repo import ROOT

SCRIPT = ROOT / "scripts" / "table6.py"
spec = importlib.util.spec_from_file_location("table6", SCRIPT)
table6 = importlib.util.module_from_spec(spec)
spec.loader.exec_module(table6)
