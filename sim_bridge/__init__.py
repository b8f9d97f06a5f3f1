"""Software-in-the-loop plant: MEDUSA 3-DOF dynamics, thruster power, evaluators."""
