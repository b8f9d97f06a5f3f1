"""Vehicle files (firmware_py.model.vehicle): the packaged ones load, `paper` is Table 2 exactly,
`dsor` carries DSOR-ISR's published values with their citations, and a defect is one line
naming the file, the field and the value."""

from __future__ import annotations

import copy
import math

import pytest
import yaml

from firmware_py.model.vehicle import (
    DIRECTORY,
    PAPER,
    VehicleFileError,
    load_vehicle,
    packaged_vehicles,
    parse_vehicle,
)

#: Table 2 of the paper, typed in again here (the vehicle file must agree with the paper, not with itself).
TABLE_2 = dict(X_u=-0.2, X_uu=-25.0, Y_v=-55.1, Y_vv=-101.3, N_r=-4.14, N_rr=-6.23, K=3.6e-3, L=0.25, m_u=37.0,
               m_v=47.0, m_r=4.64, R_a=0.66, K_e=0.259022, K_t=0.259022, P_hotel=26.0, b_friction=1e-6, n_max=71.6,
               rho=1023.0, d_p=0.076, l_y=0.15, k1=0.7, k2=1.35, C_L_max=0.5749, C_D_max=1.0383, C_D_min=0.0273,
               o_L=math.radians(-1.6157), o_D=math.radians(1.9309))


def test_the_paper_vehicle_is_table_2_with_ideal_thrusters():
    assert {k: getattr(PAPER.params, k) for k in TABLE_2} == TABLE_2
    assert PAPER.actuator.ideal and load_vehicle("paper") == load_vehicle(DIRECTORY / "paper.yaml")


def test_the_dsor_vehicle_carries_the_published_values_and_says_where_they_are():
    dsor = load_vehicle("dsor")
    p, a = dsor.params, dsor.actuator
    assert (p.m_u, p.m_v, p.m_r) == (50.0, 60.0, 4.64)  # mass 30 + added 20 / 30; 4.14 + 0.5
    assert (p.X_u, p.X_uu, p.Y_v, p.Y_vv, p.N_r, p.N_rr) == (0.0, -27.5, -55.1, -101.0, -4.14, -6.23)
    assert p.K == pytest.approx(1.77778e-6 * 45 ** 2) and p.L == 0.15
    assert (a.lag_pole_rad_s, a.delay_s, a.dead_zone, a.rate_limit_per_s) == (7.2115, 0.345, 8.6, None)
    cited = " ".join(str(v) for v in dsor.provenance.values())
    assert "dsor-isr/farol" in cited and "83ab91afea5768e1bb868ef586956ac293b3d964" in cited


def test_packaged_vehicles_are_found_by_name():
    assert {"paper", "dsor"} <= set(packaged_vehicles())
    with pytest.raises(VehicleFileError, match="not a vehicle file, nor a packaged vehicle"):
        load_vehicle("submarine")


def document():
    with open(DIRECTORY / "paper.yaml", encoding="utf-8") as stream:
        return yaml.safe_load(stream)


def mutated(change):
    d = copy.deepcopy(document())
    change(d)
    return d


@pytest.mark.parametrize("change, where", [
    (lambda d: d["dynamics"]["m_u"].update(value=-37.0), "x.yaml: dynamics.m_u.value: -37 kg is outside"),
    (lambda d: d["dynamics"]["X_u"].update(unit="kg"), "x.yaml: dynamics.X_u.unit: expected 'kg/s', got 'kg'"),
    (lambda d: d["dynamics"].pop("K"), "x.yaml: dynamics.K: required field is missing"),
    (lambda d: d["dynamics"].update(Z_w={"value": 1, "unit": "kg"}), "x.yaml: dynamics.Z_w: unknown field"),
    (lambda d: d["power"]["rho"].update(value=float("nan")), "x.yaml: power.rho.value: expected a finite number"),
    (lambda d: d["power"].update(n_max=71.6), "x.yaml: power.n_max: expected {value: <number>, unit: rev/s}"),
    (lambda d: d["actuator"]["delay"].update(value=None), "x.yaml: actuator.delay.value: expected a finite number"),
    (lambda d: d["actuator"]["dead_zone"].update(value=120), "x.yaml: actuator.dead_zone.value: 120 % is outside"),
    (lambda d: d["actuator"]["lag_pole"].update(value=0.0), "x.yaml: actuator.lag_pole.value: 0 rad/s is outside"),
    (lambda d: d.update(schema="homing-vehicle/9"), "x.yaml: schema: expected 'homing-vehicle/1'"),
    (lambda d: d.update(provenance={}), "x.yaml: provenance: expected a non-empty mapping"),
    (lambda d: d.pop("actuator"), "x.yaml: actuator: required field is missing"),
])
def test_a_defect_is_one_line_naming_file_field_and_value(change, where):
    with pytest.raises(VehicleFileError) as failure:
        parse_vehicle(mutated(change), "x.yaml")
    assert str(failure.value).startswith(where) and "\n" not in str(failure.value)


def test_a_broken_file_on_the_command_line_is_one_line_and_exit_2(tmp_path):
    import subprocess
    import sys
    bad = tmp_path / "v.yaml"
    bad.write_text(yaml.safe_dump(mutated(lambda d: d["dynamics"]["L"].update(value="long"))))
    proc = subprocess.run([sys.executable, "-m", "sim_bridge.cli.eval", "--x0", "A", "--vehicle", str(bad)],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1
    assert f"{bad}: dynamics.L.value: expected a finite number, got 'long'" in proc.stderr
