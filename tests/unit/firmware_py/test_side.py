"""The one enum of the failed side (firmware_py.side) and its translation from FTC_FAIL_SIDE."""

import pytest

from firmware_py.params import INT, ParamDef, ParamStore
from firmware_py.side import SIDE_LABELS, Side


def test_values_are_ftc_fail_side_and_labels_are_what_people_type():
    assert (int(Side.STARBOARD), int(Side.PORT)) == (1, 2)
    assert SIDE_LABELS == ("starboard", "port")
    assert f"{Side.PORT} failed" == "port failed" and str(Side.STARBOARD) == "starboard"
    for value in (Side.PORT, 2, "port", " Port "):
        assert Side.parse(value) is Side.PORT
    for bad in ("bow", 0, 3, True, 1.0, None):
        with pytest.raises(ValueError, match="failed side must be one of starboard, port"):
            Side.parse(bad)


def test_working_thruster_channel_and_mirror():
    # starboard failed: port works (channel 0), the paper's case, no mirror
    assert (Side.STARBOARD.other, Side.STARBOARD.working_channel, Side.STARBOARD.mirror) == (Side.PORT, 0, 1.0)
    assert (Side.PORT.other, Side.PORT.working_channel, Side.PORT.mirror) == (Side.STARBOARD, 1, -1.0)


def test_an_enumerated_parameter_is_translated_by_the_store():
    store = ParamStore([ParamDef("FTC_FAIL_SIDE", INT, 1, 1, 2, "", "failed side", enum=Side)])
    assert store.enum("FTC_FAIL_SIDE") is Side.STARBOARD
    store.set("FTC_FAIL_SIDE", 2)
    assert store.enum("FTC_FAIL_SIDE") is Side.PORT
    with pytest.raises(ValueError, match="range is the enum's values"):
        ParamDef("FTC_FAIL_SIDE", INT, 1, 1, 3, "", "failed side", enum=Side)
