"""core.limits' checks that the sky models, the sensors' sampling and the weather readers share,
against the ranges their docstrings give (the reference): an open range refuses its ends, a
non-negative quantity takes 0 and refuses a NaN, a turbidity is positive, a file's field that is
no number names the file, the line and the field."""

import math

import pytest

from skylight_addon.core.errors import SkylightError
from skylight_addon.core.limits import (file_number, require_between, require_non_negative,
                                        require_number, require_turbidity)
from skylight_addon.core.sky.cie_sky import CIESky
from skylight_addon.core.sky.gensky import parse_gensky_options


def test_an_open_range_refuses_its_ends():
    """(0, 1): 0.02 and 0.999 pass; 0, 1, NaN, infinity and a word are one line each, naming the
    quantity and both ends."""
    assert require_between("0.02", "precision", 0.0, 1.0) == 0.02
    assert require_between(0.999, "precision", 0.0, 1.0) == 0.999
    for bad in (0, 1, 1.0, math.nan, math.inf, "two", True):
        with pytest.raises(SkylightError, match=r"^precision .*between 0 and 1, both excluded$"):
            require_between(bad, "precision", 0.0, 1.0)


def test_non_negative_and_half_open_ranges_say_finite():
    """0 is non-negative, None is a quantity not given, -1 and NaN are refused; a range open at
    one end asks for a finite number."""
    assert require_non_negative(0, "the zenith luminance") == 0.0
    assert require_non_negative(None, "the zenith luminance") is None
    for bad in (-1, math.nan, math.inf):
        with pytest.raises(SkylightError, match="give a finite number of at least 0 cd/m2"):
            require_non_negative(bad, "the zenith luminance", unit="cd/m2")
    with pytest.raises(SkylightError, match="give a finite number up to 5 s"):
        require_number(math.inf, "--wait", high=5.0, unit="s")


def test_turbidity_is_checked_once_for_every_sky():
    """A turbidity of 0 or -1 is the same refusal from a CIE sky, a gensky option string and the
    check itself (NaN too, where a NaN can be given: gensky's parser wants a number first);
    2.45 passes."""
    assert require_turbidity(2.45) == 2.45
    for make, bads in ((require_turbidity, (0, -1, math.nan)),
                       (lambda t: CIESky(12, 40.0, 180.0, turbidity=t), (0, -1, math.nan)),
                       (lambda t: parse_gensky_options(f"+s -t {t}"), (0, -1))):
        for bad in bads:
            with pytest.raises(SkylightError, match=r"turbidity \(clear skies are about 2-6\)"):
                make(bad)


def test_a_file_field_that_is_no_number():
    """' 12.5 ' is 12.5; 'n/a', 'nan' and '-inf' name the file, the line and the field."""
    assert file_number(" 12.5 ", "a.epw", 9, "dew point") == 12.5
    for bad in ("n/a", "nan", "-inf", ""):
        with pytest.raises(SkylightError, match=rf"^a\.epw line 9: dew point '{bad}' is not a "
                                                "number$"):
            file_number(bad, "a.epw", 9, "dew point")
