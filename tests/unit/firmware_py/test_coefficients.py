"""The coefficient table loader: Table B.8 as shipped, and every kind of bad file."""

import copy
import importlib.resources

import pytest
import yaml

from coeffs import PAPER_TABLE
from firmware_py.coefficients import CoefficientFileError, load_table, parse_table
from firmware_py.law import FourierLaw, LawShape, SampledLaw
from firmware_py.side import Side

PAPER_LAMBDAS = tuple(round(0.05 * k, 2) for k in range(1, 20))


def test_table_b8_has_all_19_rows():
    table = load_table(PAPER_TABLE)
    assert table.lambdas == pytest.approx(PAPER_LAMBDAS)
    assert table.series_order == 5 and (table.lower, table.upper) == (-60.0, 60.0)
    assert table.row(0.05).theta == (100.53, 29.09, -12.70, -8.38, 4.05, 3.68, 5.24, 3.48, -6.56, -2.62, -3.14)
    assert table.row(0.95).theta[-1] == -8.87
    assert table.provenance["table"] == "B.8"


def test_table_travels_as_package_data():
    text = importlib.resources.files("coeffs").joinpath("table_b8.yaml").read_text()
    assert "lambda: 0.95" in text


def test_lookup_of_a_missing_lambda_lists_what_there_is():
    table = load_table(PAPER_TABLE)
    with pytest.raises(KeyError) as info:
        table.row(0.33)
    message = info.value.args[0]
    assert "0.33" in message and "0.05" in message and "0.95" in message


def good_document():
    with open(PAPER_TABLE) as stream:
        return yaml.safe_load(stream)


def write(tmp_path, document, name="table.yaml"):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(document) if not isinstance(document, str) else document)
    return path


def mutate(fn):
    document = copy.deepcopy(good_document())
    fn(document)
    return document


BAD_FILES = {
    "missing series_order": (lambda d: d.pop("series_order"), "series_order: required"),
    "missing provenance": (lambda d: d.pop("provenance"), "provenance: required"),
    "missing rows": (lambda d: d.pop("rows"), "rows: required"),
    "wrong schema": (lambda d: d.update(schema="other/2"), "schema"),
    "angle convention": (lambda d: d.update(angle_convention="bearing_to_recovery_point"), "angle_convention"),
    "bad saturation": (lambda d: d.update(saturation={"lower": 60, "upper": -60}), "saturation"),
    "short theta": (lambda d: d["rows"][3]["theta"].pop(), "rows[3] (lambda=0.2).theta: expected 11 numbers"),
    "nan theta": (lambda d: d["rows"][2]["theta"].__setitem__(4, float("nan")), "rows[2] (lambda=0.15).theta[4]"),
    "text theta": (lambda d: d["rows"][0]["theta"].__setitem__(0, "abc"), "rows[0] (lambda=0.05).theta[0]"),
    "duplicate lambda": (lambda d: d["rows"][1].update({"lambda": 0.05}), "rows[1] (lambda=0.05).lambda: duplicate"),
    "lambda out of range": (lambda d: d["rows"][5].update({"lambda": 1.0}), "rows[5].lambda: expected a number in (0, 1)"),
    "lambda missing": (lambda d: d["rows"][6].pop("lambda"), "rows[6].lambda: required"),
    "theta missing": (lambda d: d["rows"][7].pop("theta"), "rows[7] (lambda=0.4).theta: required"),
    "empty rows": (lambda d: d.update(rows=[]), "rows: expected a non-empty list"),
    "order mismatch": (lambda d: d.update(series_order=4), "rows[0] (lambda=0.05).theta: expected 9 numbers"),
}


@pytest.mark.parametrize("case", sorted(BAD_FILES))
def test_bad_file_fails_with_one_line_naming_file_row_and_field(tmp_path, case):
    fn, expected = BAD_FILES[case]
    path = write(tmp_path, mutate(fn))
    with pytest.raises(CoefficientFileError) as info:
        load_table(path)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(str(path) + ": ")
    assert expected in message


def test_unreadable_truncated_and_non_mapping_files(tmp_path):
    with pytest.raises(CoefficientFileError, match="cannot read"):
        load_table(tmp_path / "nope.yaml")
    text = PAPER_TABLE.read_text()
    truncated = write(tmp_path, text[: text.index("theta: [99.46") + 12], "trunc.yaml")
    with pytest.raises(CoefficientFileError, match="not valid YAML"):
        load_table(truncated)
    with pytest.raises(CoefficientFileError, match="top level"):
        load_table(write(tmp_path, "- 1\n- 2\n", "list.yaml"))
    # PyYAML's reader error spans two lines; the message stays on one, naming the character
    with pytest.raises(CoefficientFileError) as failure:
        load_table(write(tmp_path, "schema: homing-coefficients/1\nname: \x07\n", "bell.yaml"))
    message = str(failure.value)
    assert "\n" not in message and "not valid YAML" in message and "#x0007" in message


def test_extra_row_fields_are_kept():
    document = mutate(lambda d: d["rows"][0].update(provenance={"seed": 7}))
    table = parse_table(document, "mem")
    assert table.row(0.05).extra["provenance"] == {"seed": 7}




def test_the_table_loads_from_outside_the_source_tree(tmp_path):
    """The default table is found from the package, not from the working folder."""
    import os
    import subprocess
    import sys

    code = ("import coeffs, firmware_py.coefficients as c; t = c.load_table(c.default_table_path()); "
            "print(coeffs.PAPER_TABLE); print(len(t.rows), len(t.predictions))")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    proc = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env, capture_output=True, text=True,
                          timeout=60)
    if proc.returncode != 0 and "No module named" in proc.stderr:
        pytest.skip("the package is not installed in this environment (pip install . or pip install -e .)")
    assert proc.returncode == 0, proc.stderr
    path, counts = proc.stdout.split()[0], proc.stdout.split()[1:]
    assert path.endswith("coeffs/table_b8.yaml") and not path.startswith(str(tmp_path))
    assert counts == ["19", "19"]


# --- schema 3: the extended law -----------------------------------------------------------

def extended_document():
    document = good_document()
    document["schema"] = "homing-coefficients/3"
    document["rate_series"] = {"order": 1, "scale_radps": 0.1}
    document["surge_series"] = {"order": 2, "scale_mps": 0.25}
    document["hold_s"] = 0.5
    document["rows"] = document["rows"][:3]
    for k, row in enumerate(document["rows"]):
        row.pop("prediction", None)
        row["rate_theta"] = [1.0 * k, -2.0, 0.5]
        row["surge_theta"] = [4.0, 0.0, -1.0, 0.5, 0.25]
    return document


def test_a_schema_3_table_loads_with_its_law_shape_and_flies_as_a_sampled_law(tmp_path):
    table = load_table(write(tmp_path, extended_document()))
    assert table.shape == LawShape(rate_order=1, rate_scale=0.1, surge_order=2, surge_scale=0.25, hold_s=0.5)
    row = table.row(0.1)
    assert row.rate_theta == (1.0, -2.0, 0.5) and row.surge_theta == (4.0, 0.0, -1.0, 0.5, 0.25)
    assert table.vector(0.1) == (*row.theta, *row.rate_theta, *row.surge_theta)
    law = table.law(0.1, failed_side="port")
    assert isinstance(law, SampledLaw) and law.hold_s == 0.5 and law.failed_side is Side.PORT
    assert law.law == FourierLaw(row.theta, -60.0, 60.0, Side.PORT, row.rate_theta, row.surge_theta, table.shape)
    assert "rate_theta" not in row.extra and "surge_theta" not in row.extra
    # an old table flies the paper's law, pure
    old = load_table(PAPER_TABLE)
    assert old.shape == LawShape() and old.row(0.05).rate_theta == () and isinstance(old.law(0.05), FourierLaw)
    assert old.law(0.05) == FourierLaw(old.row(0.05).theta)


EXTENDED_BAD = {
    "series in schema 1": (lambda d: d.update(schema="homing-coefficients/1"), "rate_series: needs schema"),
    "no extended field": (lambda d: [d.pop(k) for k in ("rate_series", "surge_series", "hold_s")],
                          "schema: 'homing-coefficients/3' needs at least one of"),
    "rate order 0": (lambda d: d["rate_series"].update(order=0), "rate_series.order: expected an integer >= 1"),
    "surge scale": (lambda d: d["surge_series"].update(scale_mps=-1), "surge_series.scale_mps: expected a number in"),
    # a scale of 1e-308 made the extended law bang-bang, or inf - inf = NaN, i.e. a silent 0
    "rate scale tiny": (lambda d: d["rate_series"].update(scale_radps=1e-308),
                        "rate_series.scale_radps: expected a number in [0.001, 10] rad/s, got 1e-308"),
    "surge scale huge": (lambda d: d["surge_series"].update(scale_mps=1e6),
                         "surge_series.scale_mps: expected a number in [0.001, 10] m/s, got 1000000"),
    "not a mapping": (lambda d: d.update(rate_series=[1, 0.1]), "rate_series: expected a mapping"),
    "hold too long": (lambda d: d.update(hold_s=60), "hold_s: expected a number in (0, 5] s"),
    "hold text": (lambda d: d.update(hold_s="half"), "hold_s: expected a number"),
    "rate theta missing": (lambda d: d["rows"][1].pop("rate_theta"), "rows[1] (lambda=0.1).rate_theta: required"),
    "surge theta short": (lambda d: d["rows"][2]["surge_theta"].pop(),
                          "rows[2] (lambda=0.15).surge_theta: expected 5 numbers (K=2), got 4"),
    "rate theta nan": (lambda d: d["rows"][0]["rate_theta"].__setitem__(1, float("nan")),
                       "rows[0] (lambda=0.05).rate_theta[1]: expected a finite number"),
    "prediction": (lambda d: d["rows"][0].update(prediction={}), "rows[0] (lambda=0.05).prediction: the battery "
                                                                   "policy flies the paper's law only"),
    "surge theta without series": (lambda d: d.pop("surge_series"), "rows[0] (lambda=0.05).surge_theta: needs "
                                                                    "surge_series"),
}


@pytest.mark.parametrize("case", sorted(EXTENDED_BAD))
def test_a_bad_schema_3_file_fails_with_one_line_naming_the_field(tmp_path, case):
    fn, expected = EXTENDED_BAD[case]
    document = extended_document()
    fn(document)
    path = write(tmp_path, document)
    with pytest.raises(CoefficientFileError) as info:
        load_table(path)
    message = str(info.value)
    assert "\n" not in message and message.startswith(str(path) + ": ") and expected in message, message


def test_automatic_lambda_refuses_an_extended_table(tmp_path):
    from firmware_py.adaptive import AdaptiveFourierLaw
    table = load_table(write(tmp_path, extended_document()))
    with pytest.raises(ValueError, match="automatic lambda flies the paper's law only"):
        AdaptiveFourierLaw(table, "starboard")
