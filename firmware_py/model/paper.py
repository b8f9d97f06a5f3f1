"""The paper's published numbers, written once: Table 2's standardising costs,
the initial conditions of Sections 4.1 and 4.4 (chi_0w; Table 5's A, B, C) and
the rows of Tables 3 and 4 that the reproductions are compared with.

Units as the paper's, said beside each; REPRODUCTION.md explains where the
printed values differ from what produced them (Table 4's J_ISE is ten times
eq. (20)).
"""

from __future__ import annotations

import math

#: Table 2's standardising denominators: the reference law (35)-(36) from chi_0w.
J_ISE_REF = 5.1006e6  # m^2 s
J_E_REF = 5.3712e4  # J

State = tuple[float, float, float, float, float, float]

#: Worst initial condition of Section 4.1 and the initial conditions of Table 5
#: (x m, y m, psi rad, u m/s, v m/s, r rad/s; recovery point F at the origin).
CHI_0W: State = (70.26, 70.26, 5.14, 0.0, 0.0, 0.0)
NAMED_INITIAL_CONDITIONS: dict[str, State] = {
    "chi0w": CHI_0W,
    "A": (-86.0, -19.0, math.pi / 2, 0.0, 0.0, 0.0),
    "B": (-60.0, -55.0, math.pi / 2, 0.0, 0.0, 0.0),
    "C": (-30.0, -75.0, math.pi / 2, 0.0, 0.0, 0.0),
}

#: Table 3: lambda -> (J_ISE(std), J_E(std), J_Tot(std)), from chi_0w over 1600 s.
TABLE_3 = {0.05: (0.741, 0.908, 0.750), 0.20: (0.743, 0.891, 0.772), 0.35: (0.746, 0.874, 0.791),
           0.50: (0.754, 0.860, 0.807), 0.65: (0.764, 0.850, 0.820), 0.80: (0.803, 0.835, 0.829),
           0.95: (0.867, 0.824, 0.826)}

#: Table 4, "Proposed" rows: lambda -> (time to reach in min, J_ISE as printed in m^2 s, J_E in J).
#: The printed J_ISE is ten times eq. (20) (REPRODUCTION.md §3).
TABLE_4 = {0.05: (18.48, 3.7879e7, 4.8772e4), 0.50: (18.58, 3.8534e7, 4.6202e4), 0.95: (21.33, 4.4293e7, 4.4303e4)}
#: Table 4, "MPC" rows (Section 4.3's MPC from chi_0w), the same columns and the same factor ten.
TABLE_4_MPC = {0.05: (19.28, 3.8997e7, 5.6258e4), 0.50: (21.75, 4.4730e7, 4.8088e4),
               0.95: (30.83, 6.0478e7, 4.4369e4)}

#: Table 6 (DSOR-ISR's simulator, Section 4.4.1): start -> law -> (time to reach in min, energy in J).
#: Laws: "reference" (35)-(36) and the Fourier law with Table B.8's rows for lambda 0.05, 0.50, 0.95.
TABLE_6 = {
    "A": {"reference": (17.87, 5.1327e4), 0.05: (14.57, 4.8558e4), 0.50: (14.60, 4.5299e4), 0.95: (17.87, 4.3858e4)},
    "B": {"reference": (16.10, 5.0728e4), 0.05: (12.97, 4.8443e4), 0.50: (13.05, 4.4990e4), 0.95: (15.83, 4.3687e4)},
    "C": {"reference": (15.70, 5.0653e4), 0.05: (12.42, 4.8194e4), 0.50: (12.73, 4.4981e4), 0.95: (15.62, 4.3548e4)},
}
