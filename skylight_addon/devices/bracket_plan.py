"""Exposure bracket plans mapped onto the camera's own shutter speeds, and Ward's auto-range.

A plan runs from the longest to the shortest exposure in steps of N stops (3 in the seed paper;
1 or 2 also). The seed paper's dual-aperture plan for skies with the sun: f/4 from 15 s to 1/30 s,
then f/16 behind a neutral density filter from 1/15 s to 1/8000 s. Every planned value is one of
the camera's own choices, so nothing is ever sent to the camera as free text.

References
----------
1. Inanici, M., "Evaluation of high dynamic range image based sky models in lighting
   simulation", section 2.1 (../shared/seed_paper.txt): 3-stop increments; dual apertures
   f/4 and f/16 with a Kodak Wratten 2 neutral density filter (after Stumpf et al. 2004).
2. Ward, G., Photosphere (2005): shorten the range until the longest exposure is not all washed
   out and the shortest is not all black.
"""

import dataclasses
import math
import re

import numpy as np

from ..core.errors import SkylightError
from ..core.limits import require_number

#: Default neutral density of the filter used with the short (f/16) frames [optical density];
#: 3.0 (1/1000 transmission) as in Stumpf et al. (2004). Set it to the filter actually used.
DEFAULT_ND_DENSITY = 3.0

#: The ranges a plan's settings are checked against (the command line, the Capture panel and a
#: session's manifest): the step [stops], f-numbers, the filter's optical density and exposure
#: times [s].
STEP_RANGE_STOPS = (0.3, 6.0)
F_NUMBER_RANGE = (0.7, 64.0)
ND_DENSITY_RANGE = (0.0, 6.0)
SHUTTER_RANGE_S = (1.0e-5, 3600.0)

#: Mapping tolerance: a target exposure may land this many stops beyond a range end [stops].
_END_TOLERANCE_STOPS = 1.0 / 3.0

#: Nominal 1/3-stop shutter series [s labels] used to preview a plan before a camera is
#: connected (the plan itself is always made on the connected camera's own list).
STANDARD_SHUTTER_SPEEDS = (
    "30 25 20 15 13 10 8 6 5 4 3.2 2.5 2 1.6 1.3 1 0.8 0.6 0.5 0.4 0.3 1/4 1/5 1/6 1/8 1/10 "
    "1/13 1/15 1/20 1/25 1/30 1/40 1/50 1/60 1/80 1/100 1/125 1/160 1/200 1/250 1/320 1/400 "
    "1/500 1/640 1/800 1/1000 1/1250 1/1600 1/2000 1/2500 1/3200 1/4000 1/5000 1/6400 "
    "1/8000").split()

_FRACTION = re.compile(r"^\s*(\d+(?:\.\d+)?)\s*/\s*(\d+(?:\.\d+)?)\s*s?\s*$")
_DECIMAL = re.compile(r"^\s*(\d+(?:\.\d+)?)\s*(?:s|sec|\"|'')?\s*$")


def parse_shutter(label):
    """A shutter-speed label (``"1/125"``, ``"0.8"``, ``"30"``, ``"0.0100s"``) in seconds.

    Returns None for ``bulb``, zero, labels that are not a time and times too large to be one.
    """
    text = str(label).strip().lower()
    match = _FRACTION.match(text)
    if match:
        num, den = float(match.group(1)), float(match.group(2))
        seconds = num / den if den > 0 else 0.0
    else:
        match = _DECIMAL.match(text)
        seconds = float(match.group(1)) if match else 0.0
    return seconds if 0.0 < seconds < math.inf else None


def require_shutter(text, what):
    """:func:`parse_shutter` of a value the user typed [s]; a SkylightError naming ``what``
    (the option or field) when it is not a time inside ``SHUTTER_RANGE_S``."""
    value = parse_shutter(text)
    low, high = SHUTTER_RANGE_S
    if value is None or not low <= value <= high:
        shown = repr(text) if len(str(text)) <= 40 else repr(str(text)[:37] + "...")
        raise SkylightError(f"{what} {shown} is not an exposure time from {low:g} to {high:g} s "
                            "(write 15, 0.5 or 1/8000)")
    return value


def parse_aperture(label):
    """An aperture label (``"4"``, ``"f/4"``, ``"F5.6"``) as an f-number; None if not one."""
    text = str(label).strip().lower().removeprefix("f/").removeprefix("f")
    try:
        value = float(text)
    except ValueError:
        return None
    return value if value > 0 else None


def shutter_choices(labels):
    """``[(label, seconds)]`` of the camera's labels that are times, longest first."""
    pairs = [(label, parse_shutter(label)) for label in labels]
    return sorted(((lab, s) for lab, s in pairs if s), key=lambda p: -p[1])


def nearest_choice(choices, seconds):
    """The ``(label, seconds)`` of ``choices`` nearest to ``seconds`` in stops."""
    if not choices:
        raise SkylightError("the camera offers no shutter speeds; set its mode dial to M (manual)")
    return min(choices, key=lambda c: abs(math.log2(c[1] / seconds)))


@dataclasses.dataclass
class PlannedFrame:
    """One frame of a bracket.

    Attributes
    ----------
    index : int
        Position in the bracket (0 = the longest exposure).
    shutter : str
        The camera's shutter label.
    shutter_s : float
        Its exposure time [s].
    aperture : float
        f-number.
    nd_density : float
        Optical density of the filter in front of the lens (0 = none).
    group : str
        ``"long"`` or ``"short"`` in a dual-aperture plan, ``"main"`` otherwise.
    """

    index: int
    shutter: str
    shutter_s: float
    aperture: float
    nd_density: float = 0.0
    group: str = "main"

    @property
    def relative_exposure(self):
        """Exposure relative to 1 s at f/1 without filter: t / N^2 x 10^-density [s]."""
        return self.shutter_s / self.aperture**2 * 10.0 ** (-self.nd_density)

    def describe(self):
        nd = f" ND{self.nd_density:g}" if self.nd_density else ""
        unit = "" if self.shutter.endswith("s") else " s"
        return f"{self.shutter}{unit} at f/{self.aperture:g}{nd}"


@dataclasses.dataclass
class BracketPlan:
    """A bracket: the frames in shooting order plus how the plan was made.

    ``settings`` holds the parameters that made it (for the manifest), ``decisions`` the log of
    the auto-range rule.
    """

    name: str
    frames: list
    step_stops: float
    settings: dict = dataclasses.field(default_factory=dict)
    decisions: list = dataclasses.field(default_factory=list)

    @property
    def shutter_list(self):
        """The shutter labels in shooting order."""
        return [f.shutter for f in self.frames]

    @property
    def range_stops(self):
        """Stops between the largest and the smallest relative exposure."""
        exposures = [f.relative_exposure for f in self.frames]
        return math.log2(max(exposures) / min(exposures)) if len(exposures) > 1 else 0.0

    def summary(self):
        """One line per group: aperture, filter and the shutter speeds."""
        lines = []
        for group in dict.fromkeys(f.group for f in self.frames):
            frames = [f for f in self.frames if f.group == group]
            nd = f" + ND {frames[0].nd_density:g}" if frames[0].nd_density else ""
            lines.append(f"f/{frames[0].aperture:g}{nd}: " + ", ".join(f.shutter for f in frames))
        return lines

    def to_dict(self):
        return {"name": self.name, "step_stops": self.step_stops, "settings": self.settings,
                "decisions": list(self.decisions),
                "frames": [dataclasses.asdict(f) for f in self.frames]}

    @classmethod
    def from_dict(cls, data):
        return cls(name=data["name"], step_stops=data["step_stops"],
                   settings=dict(data.get("settings", {})),
                   decisions=list(data.get("decisions", [])),
                   frames=[PlannedFrame(**f) for f in data["frames"]])


def select_speeds(choices, longest_s, shortest_s, step_stops):
    """Camera shutter choices from ``longest_s`` down to ``shortest_s`` every ``step_stops``.

    Targets are ``longest_s * 2^(-k * step_stops)``; each is mapped to the nearest camera
    choice, and repeats (where the camera's list is coarser than the step) are dropped. The
    shortest end is added when the last step stops more than half a step short of it.

    Parameters
    ----------
    choices : list of (str, float)
        The camera's shutter choices (``shutter_choices``).
    longest_s, shortest_s : float
        Range ends [s].
    step_stops : float
        Step [stops], inside ``STEP_RANGE_STOPS``.
    """
    step_stops = require_number(step_stops, "the bracket step", *STEP_RANGE_STOPS, "stops")
    longest_s, shortest_s = (require_number(value, "a shutter range end [s]", *SHUTTER_RANGE_S, "s")
                             for value in (longest_s, shortest_s))
    if longest_s < shortest_s:
        longest_s, shortest_s = shortest_s, longest_s
    choices = sorted(choices, key=lambda c: -c[1])
    if not choices:
        nearest_choice(choices, longest_s)  # raises the error that explains it
    fastest, slowest = choices[-1][1], choices[0][1]
    picked = []
    k = 0
    while True:
        target = longest_s * 2.0 ** (-k * step_stops)
        if target < shortest_s * 2.0 ** (-_END_TOLERANCE_STOPS):
            break
        if target < fastest * 2.0 ** (-_END_TOLERANCE_STOPS):
            break
        if target <= slowest * 2.0**_END_TOLERANCE_STOPS or not picked:
            choice = nearest_choice(choices, target)
            if not picked or choice[1] < picked[-1][1]:
                picked.append(choice)
        k += 1
    if not picked:
        raise SkylightError(f"no shutter speed of the camera lies between {longest_s:g} s and "
                            f"{shortest_s:g} s (it offers {slowest:g} s to {fastest:g} s); "
                            "change the range")
    end = nearest_choice(choices, max(shortest_s, fastest))
    if end[1] < picked[-1][1] * 2.0 ** (-step_stops / 2.0):
        picked.append(end)  # close the range: its shortest end is always taken
    return picked


def _frames(speeds, aperture, nd_density, group, start=0):
    return [PlannedFrame(start + i, lab, s, float(aperture), float(nd_density), group)
            for i, (lab, s) in enumerate(speeds)]


def single_aperture_plan(shutter_labels, aperture=5.6, longest_s=15.0, shortest_s=1 / 8000,
                         step_stops=3.0):
    """The seed paper's cloudy-sky plan: one aperture (f/5.6), shutter 15 s to 1/8000 s.

    ``shutter_labels`` are the camera's own choices (bulb and non-times are ignored).
    """
    speeds = select_speeds(shutter_choices(shutter_labels), longest_s, shortest_s, step_stops)
    settings = {"aperture": aperture, "longest_s": longest_s, "shortest_s": shortest_s}
    return BracketPlan("single-aperture", _frames(speeds, aperture, 0.0, "main"), step_stops,
                       settings)


def dual_aperture_plan(shutter_labels, long_aperture=4.0, long_range_s=(15.0, 1 / 30),
                       short_aperture=16.0, short_range_s=(1 / 15, 1 / 8000),
                       nd_density=DEFAULT_ND_DENSITY, step_stops=3.0):
    """The seed paper's sun plan: f/4 for the long exposures, f/16 with an ND filter for the short.

    Parameters
    ----------
    shutter_labels : sequence of str
        The camera's shutter choices.
    long_aperture, short_aperture : float
        f-numbers of the two groups (paper: 4 and 16).
    long_range_s, short_range_s : (float, float)
        (longest, shortest) exposure of each group [s] (paper: 15..1/30 and 1/15..1/8000).
    nd_density : float
        Optical density of the filter on the short group (0 for none).
    step_stops : float
        Step within each group [stops].
    """
    choices = shutter_choices(shutter_labels)
    long_speeds = select_speeds(choices, *long_range_s, step_stops)
    short_speeds = select_speeds(choices, *short_range_s, step_stops)
    frames = _frames(long_speeds, long_aperture, 0.0, "long")
    frames += _frames(short_speeds, short_aperture, nd_density, "short", start=len(frames))
    settings = {"long_aperture": long_aperture, "long_range_s": list(long_range_s),
                "short_aperture": short_aperture, "short_range_s": list(short_range_s),
                "nd_density": nd_density}
    return BracketPlan("dual-aperture", frames, step_stops, settings)


@dataclasses.dataclass(frozen=True)
class ExposureStats:
    """What a test shot shows.

    Attributes
    ----------
    washed_out_fraction : float
        Saturated pixels among the pixels that are not black (a fisheye's black corners do not
        count) [0..1].
    black_fraction : float
        Black pixels among all pixels [0..1].
    clipped_pixels : int
        Number of saturated pixels (the sun still clipped when > 0).
    lit_pixels : int
        Number of pixels above the black level (a frame that records only the sun disk is not
        all black).
    """

    washed_out_fraction: float
    black_fraction: float
    clipped_pixels: int
    lit_pixels: int = 0


def exposure_stats(image, saturation_level=250, black_level=8):
    """ExposureStats of an 8-bit image: a path (JPEG, PNG; decoded at reduced size) or an array.

    ``saturation_level`` and ``black_level`` are 8-bit code values on the luma channel.
    """
    if isinstance(image, np.ndarray):
        luma = image if image.ndim == 2 else image[..., :3] @ np.array([0.299, 0.587, 0.114])
    else:
        from PIL import Image  # optional wheel (core.optional)

        with Image.open(image) as im:
            im.draft("L", (max(256, im.width // 8), max(256, im.height // 8)))
            luma = np.asarray(im.convert("L"))
    saturated = luma >= saturation_level
    black = luma <= black_level
    lit = int((~black).sum())
    return ExposureStats(float(saturated.sum() / max(1, lit)), float(black.mean()),
                         int(saturated.sum()), lit)


def auto_range(plan, shutter_labels, shoot, washed_out_limit=0.95, min_lit_pixels=4,
               min_clipped_pixels=1, log=None):
    """Ward's rule on ``plan`` with test shots; returns a new plan with its decisions logged.

    1. Drop the longest frame while a test shot at it is all washed out.
    2. Drop the shortest frame while a test shot at it is all black (fewer than
       ``min_lit_pixels`` above the black level: a frame showing only the sun disk is kept).
    3. While the shortest frame still has clipped pixels (the sun), add a frame ``step_stops``
       shorter (same aperture and filter), down to the camera's shortest speed.

    Parameters
    ----------
    plan : BracketPlan
    shutter_labels : sequence of str
        The camera's shutter choices.
    shoot : callable
        ``shoot(frame: PlannedFrame) -> ExposureStats`` takes a test shot.
    washed_out_limit : float
        Fraction of the lit pixels saturated above which a shot counts as all washed out.
    min_lit_pixels : int
        Pixels above the black level below which a shot counts as all black.
    min_clipped_pixels : int
        Saturated pixels that count as a clipped sun.
    log : callable, optional
        Called with each decision (a str) as it is made.
    """
    decisions = list(plan.decisions)

    def decide(text):
        decisions.append(text)
        if log:
            log(text)

    frames = [dataclasses.replace(f) for f in plan.frames]
    while len(frames) > 1:
        stats = shoot(frames[0])
        if stats.washed_out_fraction >= washed_out_limit:
            decide(f"longest {frames[0].describe()}: {stats.washed_out_fraction:.1%} washed out, "
                   "dropped")
            frames.pop(0)
        else:
            decide(f"longest {frames[0].describe()}: {stats.washed_out_fraction:.1%} washed out, "
                   "kept")
            break
    last_stats = None
    while len(frames) > 1:
        last_stats = shoot(frames[-1])
        lit = f"{last_stats.lit_pixels} pixels above black"
        if last_stats.lit_pixels < min_lit_pixels:
            decide(f"shortest {frames[-1].describe()}: all black ({lit}), dropped")
            frames.pop()
            last_stats = None
        else:
            decide(f"shortest {frames[-1].describe()}: {lit}, kept")
            break
    if last_stats is None:
        last_stats = shoot(frames[-1])
    choices = shutter_choices(shutter_labels)
    while last_stats.clipped_pixels >= min_clipped_pixels:
        last = frames[-1]
        shorter = [c for c in choices if c[1] < last.shutter_s * 2.0 ** (-1.0 / 6.0)]
        if not shorter:
            decide(f"{last.describe()} still has {last_stats.clipped_pixels} clipped pixels at the "
                   "camera's shortest speed: the sun stays clipped (use a denser filter)")
            break
        label, seconds = nearest_choice(shorter, last.shutter_s * 2.0 ** (-plan.step_stops))
        frames.append(dataclasses.replace(last, shutter=label, shutter_s=seconds))
        decide(f"{last.describe()} has {last_stats.clipped_pixels} clipped pixels: added "
               f"{frames[-1].describe()}")
        last_stats = shoot(frames[-1])
    if last_stats.clipped_pixels < min_clipped_pixels:
        decide(f"shortest {frames[-1].describe()}: nothing clipped")
    for i, frame in enumerate(frames):
        frame.index = i
    return BracketPlan(plan.name, frames, plan.step_stops,
                       dict(plan.settings, auto_range=True), decisions)
