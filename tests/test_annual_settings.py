"""An annual job's settings refuse hostile numbers when they are made (a SkylightError with one
line that names the option), before a cluster starts or Blender opens a scene."""

import math

import pytest

from skylight_addon.core.annual.settings import AnnualSettings
from skylight_addon.core.errors import SkylightError


@pytest.mark.parametrize("options, words", [
    ({"mf": "x"}, "--mf x"), ({"mf": math.nan}, "--mf nan"), ({"mf": 1.9}, "--mf 1.9"),
    ({"mf": 3}, "1 (145 patches), 2 (577) or 4 (2305)"), ({"mf": -1}, "--mf -1"),
    ({"samples": math.inf}, "--samples inf"), ({"samples": "1e309"}, "--samples"),
    ({"passes": 0}, "--passes 0"), ({"passes": 10 ** 9}, "--passes"),
    ({"time_limit_s": -1.0}, "--time-limit"), ({"time_limit_s": math.nan}, "--time-limit"),
    ({"method": "fast"}, "--method fast"),
])
def test_hostile_settings_are_refused_in_one_line(options, words):
    """Each bad value: a SkylightError of one line naming the option as the command spells it
    (the numbers checked by core.limits, the Reinhart subdivisions Reinhart's 1, 2 and 4)."""
    with pytest.raises(SkylightError) as error:
        AnnualSettings(**options)
    assert words in str(error.value) and "\n" not in str(error.value)


def test_numbers_given_as_text_are_read():
    """What a panel or a script hands over as text is read as the number it spells."""
    settings = AnnualSettings(mf="2", samples="256", passes="8", time_limit_s="60")
    assert (settings.mf, settings.samples, settings.passes, settings.time_limit_s) == (
        2, 256, 8, 60.0)
