"""The bakes and renders that measure a scene's daylight coefficients, as independent batches,
and their assembly into coefficient matrices.

Three kinds of coefficient, each the response of every sensor [lx] to a unit of light:

* ``sky``: each Reinhart patch (ground included) glowing with L / K = 1 inside it and 0
  elsewhere, all bounces, as a single render measures a sky: lx per unit texel value;
* ``sun-direct``: a sun of 1 lx normal illuminance at each hour's own position, light straight
  from it only (no bounce; through glazing that transmits without refraction), as a point
  source: E_n cos(i) times the transmittance along the ray to the sun, exact with one ray per
  sensor. The direct sun of the 5-phase method and of LM-83's ASE;
* ``sun-indirect``: the same sun at the centres of the patches the 2-phase sun is smeared
  into, the light that reaches the sensors after a bounce (the bake's indirect pass). It is
  smooth in the sun's position and so is carried by those patches (as the 5-phase method
  carries the sun's interreflected light).

A sky bake measures up to three patches at once in a scene of grey materials (one per colour
channel of the light: red, green and blue patches), else one. An indirect sun is one lamp per
bake: Cycles aims each light sample at one lamp of several, so three suns in one bake would
each get a third of the samples. The direct suns are measured by one of two methods
(``CoefficientJob.direct_method``): ``rays``, a render whose camera rays go from the sensors
toward a batch's suns (``blender.annual_rays``: hundreds of suns per render), or ``bake``,
one bake per sun of a Sun lamp of diameter 0 at one sample (the same numbers, for a Blender
without custom cameras or a scene whose materials tell ray types apart). With the ``render`` sky method (``CoefficientJob.sky_method``) the sky
patches and the indirect suns are not baked: each ``hemisphere`` batch is one render of them all
at every sensor (``blender.annual_camera``), an independent pass of ``pass_samples`` samples
with its own seed, and the coefficients are the mean of the passes (each pass an unbiased
estimate, so that the spread between passes measures the noise; ``core.annual.progressive``).
A batch is one Dask
task; its result is keyed by the batch and written into its own rows once, so a batch that
runs twice (a lost worker) is not counted twice and one that never reports leaves the
assembly incomplete, which is an error.
"""

import hashlib
from dataclasses import dataclass, field

import numpy as np

from ..errors import SkylightError
from . import reinhart

KINDS = ("sky", "sun-direct", "sun-indirect")
#: The batch kind of the ``render`` sky method: one pass of every sky patch and indirect sun.
HEMISPHERE = "hemisphere"
#: The batch kind of a view's cells for annual glare (``core.annual.glare``): their
#: transmittance, one ray each from the eye.
VIEW_CELLS = "view-cells"
#: How the sky patches and indirect suns are measured.
SKY_METHODS = ("render", "bake")
#: Seeds set aside for the bakes of one batch (its bakes take seed, seed + 1, ...).
SEEDS_PER_BATCH = 1024


@dataclass(frozen=True)
class Batch:
    """One task: ``kind``, its items (patch numbers, or sun directions (M, 3) in site axes),
    the rows they fill in that kind's matrix, and the Cycles seed of its first bake."""

    key: str
    kind: str
    items: tuple
    rows: tuple
    seed: int


@dataclass(frozen=True)
class CoefficientJob:
    """What every batch of one scene shares (sent once to each worker).

    Attributes
    ----------
    blend : bytes
        The .blend file's content (workers write it to a file of their own).
    blend_name : str
    points, normals : ndarray (N, 3)
        Sensors [m] and unit normals, world axes.
    mf : int
    samples : int
        Cycles samples per sensor in every bake.
    channels : int
        Sky patches per bake: 3 (grey scene) or 1.
    threads : int
        Cycles threads per worker (0: all).
    north_offset_deg : float
        The scene's north offset: site directions are turned by it into the world.
    texture_width : int
        Width of the patch textures [px].
    direct_method : {"rays", "bake"}
        How the direct suns are measured (module docstring).
    sky_method : {"bake", "render"}
        How the sky patches and indirect suns are measured (module docstring).
    pass_samples : int
        Camera samples per sensor in each pass of the ``render`` method.
    device : {"auto", "cpu", "gpu"}
        Cycles' device on the workers (``blender.render_setup.resolve_device``).
    """

    blend: bytes
    blend_name: str
    points: np.ndarray
    normals: np.ndarray
    mf: int
    samples: int
    channels: int = 3
    threads: int = 0
    north_offset_deg: float = 0.0
    texture_width: int = 256
    direct_method: str = "rays"
    sky_method: str = "bake"
    pass_samples: int = 0
    device: str = "cpu"

    @property
    def digest(self):
        """A short hash of everything the coefficients depend on (the task keys' prefix)."""
        h = hashlib.sha256(self.blend)
        for array in (self.points, self.normals):
            h.update(np.ascontiguousarray(array, dtype=np.float64).tobytes())
        h.update(repr((self.mf, self.samples, self.channels, self.north_offset_deg,
                       self.texture_width, self.direct_method, self.sky_method,
                       self.pass_samples, self.device)).encode())
        return h.hexdigest()[:12]


@dataclass
class Coefficients:
    """Assembled coefficients [lx per unit]: ``sky`` (patches, sensors), ``sun_direct``
    (suns, sensors) for the hours' suns and ``centre_indirect`` (C, sensors) for suns at the
    centres of the patches ``centre_patches`` (C,)."""

    sky: np.ndarray
    sun_direct: np.ndarray
    centre_patches: np.ndarray
    centre_indirect: np.ndarray
    seconds: dict = field(default_factory=dict)


def _chunks(count, size):
    return [range(start, min(start + size, count)) for start in range(0, count, size)]


def plan_batches(job, sun_directions, centre_patches, seed=0, bakes_per_batch=4,
                 suns_per_batch=512, passes=1, views=()):
    """Every batch of a job: the sky patches, the hours' suns and the centre patches' suns.

    The hours' suns give the direct coefficients, the suns at the centres of
    ``centre_patches`` the indirect ones.

    Parameters
    ----------
    job : CoefficientJob
        The scene, sensors, subdivision and sky method.
    sun_directions : ndarray (M, 3)
        Unit vectors to the suns of the hours with sun, site axes.
    centre_patches : array of int
        Sky patches whose centres carry the sun's interreflected light.
    seed : int
        Base Cycles seed; each bake gets its own (a bake's noise is independent of the others').
    bakes_per_batch : int
        Bakes in one task (sky and indirect suns).
    suns_per_batch : int
        Direct suns in one task.
    passes : int
        Independent passes of the ``render`` sky method (its ``hemisphere`` batches, last).
    views : sequence of (eye, line_of_sight, up)
        Views for annual glare: one ``view-cells`` batch each, first (3-vectors, world axes).

    Returns
    -------
    list of Batch
        Each with its key, kind, items, rows of the coefficients and seed.

    Raises
    ------
    SkylightError
        For an unknown sky method, or the render method without a pass.
    """
    centres = reinhart.patch_directions(job.mf)[np.asarray(centre_patches, dtype=int)]
    work = {"sky": np.arange(reinhart.patch_count(job.mf)),
            "sun-direct": np.asarray(sun_directions, dtype=np.float64).reshape(-1, 3),
            "sun-indirect": centres}
    per_batch = {"sky": job.channels * int(bakes_per_batch), "sun-direct": int(suns_per_batch),
                 "sun-indirect": int(bakes_per_batch)}
    if job.sky_method not in SKY_METHODS:
        raise SkylightError(f"sky method {job.sky_method!r}: use one of {', '.join(SKY_METHODS)}")
    kinds = KINDS if job.sky_method == "bake" else ("sun-direct",)
    batches = [Batch(f"skylight-annual-{job.digest}-{VIEW_CELLS}-{index}", VIEW_CELLS,
                     tuple(tuple(float(x) for x in vector) for vector in view), (index, index + 1),
                     0) for index, view in enumerate(views)]
    for kind in kinds:
        for index, rows in enumerate(_chunks(len(work[kind]), per_batch[kind])):
            items = work[kind][rows.start:rows.stop]
            items = tuple(int(p) for p in items) if kind == "sky" else tuple(map(tuple, items))
            batches.append(Batch(f"skylight-annual-{job.digest}-{kind}-{index}", kind, items,
                                 (rows.start, rows.stop), int(seed) + SEEDS_PER_BATCH * len(batches)))
    if job.sky_method == "render":
        if int(passes) < 1:
            raise SkylightError("the render method needs at least one pass")
        items = tuple(map(tuple, centres))
        for index in range(int(passes)):
            batches.append(Batch(f"skylight-annual-{job.digest}-{HEMISPHERE}-{index}", HEMISPHERE,
                                 items, (index, index + 1),
                                 int(seed) + SEEDS_PER_BATCH * len(batches)))
    return batches


def pass_means(job, batches, results):
    """The ``render`` method's passes that have arrived, averaged.

    Parameters
    ----------
    job : CoefficientJob
        The job (its subdivision).
    batches : sequence of Batch
        The job's batches (`plan_batches`).
    results : dict
        Batch key -> its result array, for those that have arrived.

    Returns
    -------
    sky : ndarray (patches, sensors) or None
        The mean of the passes' patch rows [lx per unit of the sky vector].
    centre_indirect : ndarray (C, sensors) or None
        The mean of their sun rows [lx per lx].
    count : int
        How many passes they average; 0 (and None, None) when none has arrived.
    """
    passes = [np.asarray(results[b.key], dtype=np.float64) for b in batches
              if b.kind == HEMISPHERE and b.key in results]
    if not passes:
        return None, None, 0
    patches = reinhart.patch_count(job.mf)
    mean = np.mean(passes, axis=0)
    return mean[:patches], mean[patches:], len(passes)


def assemble(job, batches, results, sun_count, centre_patches, partial=False):
    """The ``Coefficients`` of a job from its batches' results.

    Every batch's rows are written once, and a missing or misshapen result is an error. The
    ``render`` method's passes are averaged; with ``partial`` the passes that have arrived are
    enough (at least one; the direct suns must all be there).

    Parameters
    ----------
    job : CoefficientJob
        The job.
    batches : sequence of Batch
        Its batches (`plan_batches`).
    results : dict
        Batch key -> (items, sensors) array.
    sun_count : int
        The hours with sun.
    centre_patches : array of int
        The patches whose centres carry the sun's interreflected light.
    partial : bool
        Accept the render method's passes that have arrived.

    Returns
    -------
    Coefficients
        The sky, direct-sun and centre-indirect coefficients [lx per unit].

    Raises
    ------
    SkylightError
        For a result that never arrived, one of the wrong shape, or coefficients no batch covers.
    """
    sensors = len(job.points)
    sizes = {"sky": reinhart.patch_count(job.mf), "sun-direct": sun_count,
             "sun-indirect": len(centre_patches)}
    matrices = {kind: np.full((size, sensors), np.nan) for kind, size in sizes.items()}
    patches = reinhart.patch_count(job.mf)
    for batch in batches:
        if batch.kind == VIEW_CELLS:
            continue
        if batch.key not in results:
            if partial and batch.kind == HEMISPHERE:
                continue
            raise SkylightError(f"the coefficients of {batch.key} never arrived; run the job "
                                "again")
        values = np.asarray(results[batch.key], dtype=np.float64)
        start, stop = batch.rows
        expected = ((patches + len(centre_patches), sensors) if batch.kind == HEMISPHERE
                    else (stop - start, sensors))
        if values.shape != expected:
            raise SkylightError(f"{batch.key} returned {values.shape}, not {expected}")
        if batch.kind != HEMISPHERE:
            matrices[batch.kind][start:stop] = values
    if job.sky_method == "render":
        sky, indirect, count = pass_means(job, batches, results)
        if count:
            matrices["sky"], matrices["sun-indirect"] = sky, indirect
    missing = [kind for kind, m in matrices.items() if np.isnan(m).any()]
    if missing:
        raise SkylightError(f"no batch covers part of the {', '.join(missing)} coefficients")
    return Coefficients(matrices["sky"], matrices["sun-direct"],
                        np.asarray(centre_patches, dtype=int), matrices["sun-indirect"])
