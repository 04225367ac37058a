"""The tethered camera through python-gphoto2 (libgphoto2).

gphoto2 is imported when a camera is first used; where it cannot be imported (there are no
python-gphoto2 wheels for Windows) a SkylightError says that the camera features are unavailable
and that the light meter still works. Every setting is chosen among the widget's own choices
(free text can crash libgphoto2); a value the camera does not offer is an error listing what it
does offer. The driver talks to any object with python-gphoto2's interface (``gp.Camera``,
widgets with ``get_child_by_name/get_value/set_value/get_choices``, ``gp.GPhoto2Error``), so the
test simulators run through the same code as a real camera.

References
----------
1. python-gphoto2 2.6 / libgphoto2 2.5.34 (../shared/protocols.md: widget names, error codes).
"""

import math
import time
from pathlib import Path

from ..core.atomic import atomic_path
from ..core.errors import SkylightError
from .bracket_plan import parse_aperture, parse_shutter

#: Setting kind -> widget names tried in order (Canon EOS, Nikon, generic PTP).
WIDGETS = {
    "shutter": ("shutterspeed", "shutterspeed2"),
    "aperture": ("aperture", "f-number"),
    "iso": ("iso", "isospeed"),
    "whitebalance": ("whitebalance",),
    "capturetarget": ("capturetarget",),
    "imageformat": ("imageformat", "imagequality"),
    "model": ("cameramodel", "model"),
}

#: Capture targets by short name.
TARGETS = {"ram": "Internal RAM", "card": "Memory card"}

#: libgphoto2 error codes the driver explains.
GP_ERROR_IO_USB_CLAIM = -53
GP_ERROR_CAMERA_BUSY = -110
GP_ERROR_MODEL_NOT_FOUND = -105

GVFS_EXPLANATION = (
    "could not claim the camera's USB device (-53): another program holds it, usually the "
    "desktop's camera auto-mount (gvfs). Unmount the camera in the file manager or stop it with "
    "`gio mount -s gphoto2` (or `pkill gvfs-gphoto2-volume-monitor`), then connect again"
)


class CameraError(SkylightError):
    """The camera failed or refused something."""


class CameraDisconnected(CameraError):
    """The camera went away (unplugged, switched off) during an operation."""


class SettingNotTaken(CameraError):
    """The camera accepted a setting but kept another value (mode dial, lens, lock)."""


def import_gphoto2():
    """The python-gphoto2 module, or SkylightError saying that capture is unavailable here."""
    try:
        import gphoto2  # optional: no Windows wheels
    except ImportError as err:
        raise SkylightError(
            "camera features are unavailable on this system: python-gphoto2 cannot be imported "
            f"({err}; there are no python-gphoto2 wheels for Windows). The light meter still works"
        ) from err
    return gphoto2


def gphoto2_status():
    """``(available: bool, message: str)`` for the panels: whether camera control can work here."""
    try:
        gp = import_gphoto2()
    except SkylightError as err:
        return False, str(err)
    return True, f"python-gphoto2 {getattr(gp, '__version__', '')}".strip()


def _matches(kind, choice, wanted):
    """Whether the camera's label ``choice`` is the value ``wanted`` of setting ``kind``."""
    if str(choice).strip().lower() == str(wanted).strip().lower():
        return True
    if kind == "shutter":
        a, b = parse_shutter(choice), parse_shutter(wanted)
        return bool(a and b) and abs(math.log2(a / b)) < 0.05
    if kind == "aperture":
        a, b = parse_aperture(choice), parse_aperture(wanted)
        return bool(a and b) and abs(a - b) < 0.05
    return False


def image_format_choice(choices, wanted):
    """The camera label for ``wanted`` in ``"jpeg"``, ``"raw"``, ``"raw+jpeg"`` (or a label).

    Prefers the largest, finest JPEG (``L`` in libgphoto2 >= 2.5.33, ``Large Fine JPEG`` before).
    """
    labels = list(choices)
    want = wanted.lower().replace(" ", "")
    if want not in ("jpeg", "raw", "raw+jpeg"):
        return next((c for c in labels if c.lower() == wanted.lower()), None)

    def is_raw(label):
        return "raw" in label.lower() or "cr2" in label.lower() or "cr3" in label.lower()

    def jpeg_rank(label):
        text = label.lower().replace("raw", "").replace("+", "").strip()
        if text in ("l", "large fine jpeg"):
            return 0
        return 1 if "large" in text else 2

    if want == "raw":
        pure = [c for c in labels if is_raw(c) and "+" not in c]
        return pure[0] if pure else None
    if want == "raw+jpeg":
        both = sorted((c for c in labels if is_raw(c) and "+" in c), key=jpeg_rank)
        return both[0] if both else None
    jpegs = sorted((c for c in labels if not is_raw(c)), key=jpeg_rank)
    return jpegs[0] if jpegs else None


class Camera:
    """A tethered camera.

    Parameters
    ----------
    gp : module, optional
        python-gphoto2 or an object with its interface (default: ``import gphoto2``).
    busy_retries : int
        Retries of an operation answered "busy" (-110).
    busy_backoff_s : float
        First wait before a retry; doubled after each [s].
    event_timeout_ms : int
        Wait for camera events after a capture, per event [ms].
    companion_wait_s : float
        Longest wait for the second file of a RAW + JPEG capture [s].
    """

    def __init__(self, gp=None, busy_retries=5, busy_backoff_s=0.5, event_timeout_ms=100,
                 companion_wait_s=5.0):
        self.gp = gp if gp is not None else import_gphoto2()
        self.busy_retries = int(busy_retries)
        self.busy_backoff_s = float(busy_backoff_s)
        self.event_timeout_ms = int(event_timeout_ms)
        self.companion_wait_s = float(companion_wait_s)
        self._camera = None
        self.summary = ""
        self.log = []

    # -- errors ----------------------------------------------------------------------------
    def _call(self, what, func, *args):
        """Call a libgphoto2 function, retrying "busy" with backoff and explaining the rest."""
        wait_s = self.busy_backoff_s
        for attempt in range(self.busy_retries + 1):
            try:
                return func(*args)
            except self.gp.GPhoto2Error as err:
                code = getattr(err, "code", None)
                if code == GP_ERROR_CAMERA_BUSY and attempt < self.busy_retries:
                    self.log.append(f"{what}: camera busy (-110), retry {attempt + 1} in "
                                    f"{wait_s:g} s")
                    time.sleep(wait_s)
                    wait_s *= 2.0
                    continue
                raise self._explain(what, err) from err
        raise AssertionError("unreachable")

    def _explain(self, what, err):
        code = getattr(err, "code", None)
        if code == GP_ERROR_IO_USB_CLAIM:
            return CameraError(GVFS_EXPLANATION)
        if code == GP_ERROR_MODEL_NOT_FOUND:
            return CameraDisconnected(
                "no camera found (-105): connect it by USB, switch it on and set it to PTP/"
                "tethering, then connect again")
        if code == GP_ERROR_CAMERA_BUSY:
            return CameraError(f"{what}: the camera stayed busy (-110) after "
                               f"{self.busy_retries} retries; wait for it to finish and resume")
        if code in (-1, -7, -10, -52):
            return CameraDisconnected(
                f"{what} failed: {err} ({code}); check that the camera is connected and switched "
                "on, then resume the session")
        return CameraError(f"{what} failed: {err} ({code})")

    # -- connection ------------------------------------------------------------------------
    @property
    def connected(self):
        return self._camera is not None

    def connect(self):
        """Detect and connect the first camera found; returns self."""
        if self._camera is not None:
            return self
        camera = self.gp.Camera()
        self._call("connecting to the camera", camera.init)
        self._camera = camera
        try:
            self.summary = str(self._call("reading the camera summary", camera.get_summary))
        except CameraError:
            self.summary = ""
        return self

    def close(self):
        """Release the camera (safe to call twice)."""
        if self._camera is not None:
            camera, self._camera = self._camera, None
            try:
                camera.exit()
            except self.gp.GPhoto2Error:
                pass

    def __enter__(self):
        return self.connect()

    def __exit__(self, *exc):
        self.close()

    def _need(self):
        if self._camera is None:
            raise CameraError("the camera is not connected; connect it first")
        return self._camera

    # -- configuration ---------------------------------------------------------------------
    def _config(self):
        return self._call("reading the camera configuration", self._need().get_config)

    def _widget(self, config, kind):
        for name in WIDGETS.get(kind, (kind,)):
            try:
                return config.get_child_by_name(name)
            except self.gp.GPhoto2Error:
                continue
        return None

    def choices(self, kind):
        """The camera's own choices for ``kind`` (a key of WIDGETS or a widget name)."""
        widget = self._widget(self._config(), kind)
        if widget is None:
            return []
        try:
            return [str(c) for c in widget.get_choices()]
        except self.gp.GPhoto2Error:
            return []

    def get(self, kind):
        """The current value (str) of setting ``kind``; None where the camera has no such widget."""
        widget = self._widget(self._config(), kind)
        return None if widget is None else str(widget.get_value())

    def model(self):
        """The camera's model name."""
        return self.get("model") or next(
            (line.split(":", 1)[1].strip() for line in self.summary.splitlines()
             if line.strip().startswith("Model:")), "camera")

    def settings(self):
        """The current values of every known setting the camera has (dict kind -> str)."""
        config = self._config()
        out = {}
        for kind in WIDGETS:
            widget = self._widget(config, kind)
            if widget is not None:
                out[kind] = str(widget.get_value())
        return out

    def set(self, **wanted):
        """Set settings (kind=value) among the camera's own choices, then check they took.

        Returns the labels set (dict kind -> label). Values not offered raise CameraError
        listing the offer; kinds the camera lacks raise CameraError too (see ``configure`` for
        the lenient version).
        """
        config = self._config()
        chosen = {}
        for kind, value in wanted.items():
            widget = self._widget(config, kind)
            if widget is None:
                raise CameraError(f"this camera has no {kind} setting; leave that option out "
                                  "for this camera")
            offer = [str(c) for c in widget.get_choices()]
            if kind == "imageformat":
                label = image_format_choice(offer, str(value))
            elif kind == "capturetarget":
                label = TARGETS.get(str(value).lower(), str(value))
                label = next((c for c in offer if c.lower() == label.lower()), None)
            else:
                label = next((c for c in offer if _matches(kind, c, value)), None)
            if label is None:
                raise CameraError(f"the camera does not offer {kind} {value!r}; it offers: "
                                  + ", ".join(offer))
            widget.set_value(label)
            chosen[kind] = label
        if not chosen:
            return chosen
        self._call("changing camera settings", self._need().set_config, config)
        check = self._config()
        for kind, label in chosen.items():
            now = str(self._widget(check, kind).get_value())
            if now != label:
                raise SettingNotTaken(
                    f"the camera did not take {kind} {label!r} (it still reports {now!r}); set the "
                    "mode dial to M (manual), check the lens and any lock, then try again")
        return chosen

    def configure(self, iso=100, whitebalance="Daylight", capturetarget="ram", imageformat=None,
                  aperture=None):
        """Session settings: ISO, white balance, capture target, image format, aperture.

        A setting given as None is left alone; one the camera lacks altogether is skipped and
        noted in ``log`` (the virtual camera has no ISO). Returns the labels set.
        """
        wanted = {"iso": iso, "whitebalance": whitebalance, "capturetarget": capturetarget,
                  "imageformat": imageformat, "aperture": aperture}
        config = self._config()
        present = {}
        for kind, value in wanted.items():
            if value is None:
                continue
            if self._widget(config, kind) is None:
                self.log.append(f"the camera has no {kind} setting; {kind} {value} not set")
            else:
                present[kind] = value
        return self.set(**present)

    def expose(self, frame):
        """Set the shutter speed and aperture of a PlannedFrame; returns the labels set."""
        return self.set(shutter=frame.shutter, aperture=frame.aperture)

    # -- capture ---------------------------------------------------------------------------
    def capture(self, folder, stem, delete_from_camera=False):
        """Take one frame and download it (and any companion file, e.g. RAW + JPEG) at once.

        Files are written atomically as ``folder/stem.EXT`` (extension from the camera's name,
        lower case); a write that fails (disk full, read-only folder) raises its ``OSError``.
        With ``delete_from_camera`` the files are deleted from the camera after download (only
        needed when capturing to the memory card); a delete that fails is noted in ``log`` and
        leaves the file on the camera.

        Returns
        -------
        list of pathlib.Path
        """
        gp, camera = self.gp, self._need()
        expected = 2 if "+" in (self.get("imageformat") or "") else 1  # RAW + JPEG: two files
        shot = self._call("capturing", camera.capture, gp.GP_CAPTURE_IMAGE)
        remote = [(shot.folder, shot.name)]
        deadline = time.monotonic() + self.companion_wait_s
        for _ in range(200):  # drain events until timeout: companion files arrive as FILE_ADDED
            kind, data = self._call("waiting for camera events", camera.wait_for_event,
                                    self.event_timeout_ms)
            if kind == gp.GP_EVENT_FILE_ADDED and (data.folder, data.name) not in remote:
                remote.append((data.folder, data.name))
            elif kind == gp.GP_EVENT_TIMEOUT:
                if len(remote) >= expected or time.monotonic() > deadline:
                    break
        saved = []
        for cam_folder, name in remote:
            target = Path(folder) / f"{stem}{Path(name).suffix.lower()}"
            camfile = self._call("downloading", camera.file_get, cam_folder, name,
                                 gp.GP_FILE_TYPE_NORMAL)
            data = self._call("downloading", camfile.get_data_and_size)
            with atomic_path(target, overwrite=False) as tmp:
                tmp.write_bytes(data)  # written here, so that a full disk is an OSError
            saved.append(target)
            if delete_from_camera:  # the file is safe on disk: a failed delete only leaves it
                try:
                    self._call("deleting from the camera", camera.file_delete, cam_folder, name)
                except CameraError as err:
                    self.log.append(f"{err}; {name} stays on the camera")
        return saved
