"""The settings of one annual job (``skylight annual``'s options, the Annual panel's), checked
once when they are made, before a cluster starts or Blender opens the scene."""

from dataclasses import dataclass

from ..errors import SkylightError
from ..limits import require_positive, require_whole
from . import plan
from .cluster import CONNECT_TIMEOUT_S, check_job_options
from .sky_matrix import GENDAYMTX_WATER_CM

#: Sky or indirect sun bakes per task (a task also opens its copy of the .blend once).
BAKES_PER_TASK = 8
#: Direct suns per task (one render of rays, or one bake each).
SUNS_PER_TASK = 512
#: Passes of the render method by default, and at most (a target or time limit stops it).
DEFAULT_PASSES = 4
MAX_PASSES = 32
#: The sky methods a job is asked for.
METHODS = ("auto", *plan.SKY_METHODS)


@dataclass(frozen=True)
class AnnualSettings:
    """How an annual job measures and what it records (the scene, the weather file and the
    output folder aside).

    Attributes
    ----------
    mf : int
        Reinhart subdivision of the sky: 1 (145 patches), 2 (577) or 4 (2305).
    samples : int
        Cycles samples per sensor in every bake [samples].
    seed : int
        The Cycles noise seed.
    scheduler : str or None
        A Dask scheduler's address (``tcp://HOST:8786``); None: a local cluster.
    workers : int or None
        Local worker processes (default: ``annual_job.local_worker_count()``, one per CPU; at
        most what this machine runs: ``core.annual.cluster.machine_workers``).
    overwrite : bool
        Replace existing outputs in the output folder.
    sensor_objects : list of str or None
        Sensor grids to measure; every grid when None.
    command : str or None
        The command line, for the record.
    connect_timeout_s : float
        Time the scheduler has to answer [s] (``core.annual.cluster.probe_scheduler``).
    bakes_per_task, suns_per_task : int
        Sky or indirect sun bakes, and direct suns, in one task.
    water_cm : float or None
        The skies' precipitable water [cm] (gendaymtx's by default; None: each record's from
        its dew point), ``core.annual.sky_matrix``.
    sun_at : str
        ``"middle"`` or ``"stamp"``: where in each record's interval its sun is.
    method : {"auto", "render", "bake"}
        How the sky patches and indirect suns are measured: ``render``, every one in each pass
        of one render (``annual_camera``; Blender 4.5 and later, no material telling rays
        apart), or ``bake``, one bake per patch group and per sun; ``auto`` picks ``render``
        where it can.
    passes : int or None
        Independent passes of the render method, 1 to ``MAX_PASSES``, each of
        ``PASS_SAMPLES_FACTOR * samples`` camera samples per sensor (default
        ``DEFAULT_PASSES``, the same samples split into one pass per worker where there are
        more workers; ``MAX_PASSES`` when a target or a time limit may stop the job earlier).
    target : dict or None
        Standard errors to stop at (``core.annual.progressive.parse_target``) [points].
    time_limit_s : float or None
        Stop after the first pass that ends past this time [s] (the direct suns and one pass
        are always measured).
    device : {"auto", "cpu", "gpu"}
        Cycles' device on the workers: ``auto`` a GPU where Cycles has one (CUDA, OptiX, HIP,
        Metal, oneAPI), else the CPU; the custom cameras run on the CPU unless through OptiX.
    glare_views : list of str or None
        Cameras of the scene whose views get annual glare (``core.annual.glare``); an empty
        list: every camera; None: no glare.

    Raises
    ------
    SkylightError
        When made with an ``mf`` other than 1, 2 or 4, ``samples``, ``seed``, ``workers``,
        ``scheduler`` or ``connect_timeout_s`` that ``core.annual.cluster.check_job_options``
        refuses, an unknown ``method``, ``passes`` out of range or a ``time_limit_s`` that is
        not positive (``core.limits``).

    Examples
    --------
    >>> AnnualSettings(mf=2, samples="256", passes=8).samples
    256
    """

    mf: int = 1
    samples: int = 1024
    seed: int = 0
    scheduler: str = None
    workers: int = None
    overwrite: bool = False
    sensor_objects: list = None
    command: str = None
    connect_timeout_s: float = CONNECT_TIMEOUT_S
    bakes_per_task: int = BAKES_PER_TASK
    suns_per_task: int = SUNS_PER_TASK
    water_cm: float = GENDAYMTX_WATER_CM
    sun_at: str = "middle"
    method: str = "auto"
    passes: int = None
    target: dict = None
    time_limit_s: float = None
    device: str = "auto"
    glare_views: list = None

    def __post_init__(self):
        mf = require_whole(self.mf, "--mf", 1, 4)
        if mf not in (1, 2, 4):
            raise SkylightError(f"--mf {self.mf}: the Reinhart subdivision is 1 (145 patches), "
                                "2 (577) or 4 (2305)")
        samples, seed, workers, _, timeout_s = check_job_options(
            self.samples, self.seed, self.workers, self.scheduler, self.connect_timeout_s)
        if self.method not in METHODS:
            raise SkylightError(f"--method {self.method}: use auto, render or bake")
        checked = {"mf": mf, "samples": samples, "seed": seed, "workers": workers,
                   "connect_timeout_s": timeout_s, "target": dict(self.target or {}),
                   "device": str(self.device).lower()}
        if self.passes is not None:
            checked["passes"] = require_whole(self.passes, "--passes", 1, MAX_PASSES)
        if self.time_limit_s is not None:
            checked["time_limit_s"] = require_positive(self.time_limit_s, "--time-limit",
                                                       unit="s")
        for name, value in checked.items():
            object.__setattr__(self, name, value)

    @property
    def stops_early(self):
        """Whether a target or a time limit may stop the render method's passes."""
        return bool(self.target) or self.time_limit_s is not None
