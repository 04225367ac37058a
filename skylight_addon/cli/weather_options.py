"""The ``--water`` and ``--sun-at`` options that ``sky``, ``render`` and ``annual`` share:
a weather sky made as a modeller's Radiance run makes it (``core.weather.sky_options``)."""

from ..core.errors import SkylightError
from ..core.weather.sky_options import with_options

WATER_HELP = ("precipitable water of a Perez sky (perez:, epw:, wea:) [cm], e.g. 2 as "
              "Radiance's gendaylit and gendaymtx fix it, or dew (from the record's dew point)")
SUN_AT_HELP = ("with an epw:/wea: sky: the sun of a record at its interval's middle or at its "
               "stamp (the file's convention: see the note on which one its irradiances close "
               "with)")


def add_arguments(parser, water_default=None):
    """Add ``--water CM|dew`` and ``--sun-at middle|stamp`` to ``parser``."""
    parser.add_argument("--water", metavar="CM|dew", default=water_default, help=WATER_HELP)
    parser.add_argument("--sun-at", choices=("middle", "stamp"), help=SUN_AT_HELP)


def sky_with_options(args):
    """``args.sky`` with ``--water`` and ``--sun-at`` added as its spec options."""
    if args.sky is None:
        if args.water is not None or args.sun_at is not None:
            raise SkylightError("--water and --sun-at shape a --sky perez:/epw:/wea: sky: give "
                                "the --sky")
        return None
    return with_options(args.sky, args.water, args.sun_at)
