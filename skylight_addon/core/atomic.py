"""Atomic output files: write to a temporary file beside the target, then rename.

A failure part-way leaves no half-written output, and an existing file is replaced only when
the caller says so (DESIGN.md: outputs never overwrite a user's file silently). Without
``overwrite`` the finished file is put in place by a hard link, which the file system refuses
when the name exists: a file that appears there while the output is written (another program,
another run) is kept, and the write fails, instead of the check at the start being trusted.

A job with several outputs writes them into a staging folder beside their destination
(:func:`staging_folder`), which holds a lock while its job runs; the staging folders of jobs
that were killed are found by their released lock and removed by the next job
(:func:`remove_stale_staging`). :func:`output_folder` makes a job's output folder and removes
it again when the job fails before writing anything there. :func:`write_problem` turns an
``OSError`` of a write (disk full, read-only) into the one line a user reads.

No output may be one of its command's inputs (DESIGN.md), overwriting allowed or not:
:func:`check_not_inputs` refuses, before any work, an output path that resolves to an input
(the same path once links are followed, or the same file: a hard link), and while a command
runs under :func:`protecting` every write checks its target against the inputs again
(:func:`check_writable`, :func:`place`). :func:`check_name` refuses a name the file system
cannot hold.
"""

import contextlib
import errno
import os
import shutil
import tempfile
import time
from pathlib import Path

from .errors import SkylightError
from .finite import check_csv_text, json_text
from .provenance import plain


# -- outputs that are inputs, names the file system cannot hold --------------------------------
#: The inputs of the running commands (:func:`protecting`): a list of (name, identity) pairs
#: each, the identity ``(real path, (device, inode))`` of :func:`_identity`.
_PROTECTED = []


def _identity(path):
    """``(real path, (device, inode))`` of ``path``; the second is None when it is no file."""
    try:
        real = os.path.realpath(path)
    except (OSError, ValueError):  # a NUL in the name
        real = os.path.abspath(path)
    try:
        info = os.stat(path)
    except (OSError, ValueError):
        return real, None
    return real, (info.st_dev, info.st_ino)


def _refusal(path, source, option=None):
    named = f"{option} {path}" if option else str(path)
    return SkylightError(f"{named} is the input {source}: an output never replaces one of its "
                         "command's inputs, even with --overwrite; choose another name or "
                         "folder for the output")


def check_not_inputs(outputs, inputs):
    """Raise SkylightError when one of ``outputs`` names one of ``inputs``.

    Parameters
    ----------
    outputs : iterable of (str, path)
        Each output as ``(option, path)``: the option that names it (``--csv``; "" for none)
        and the file it writes.
    inputs : iterable of path
        The files the command reads.

    Raises
    ------
    SkylightError
        The first output that is an input: the same path once links are followed
        (``os.path.realpath``) or the same file (``os.path.samefile``: hard links too).
    """
    known = [(str(path), _identity(path)) for path in inputs]
    for option, path in outputs:
        check_name(path, option)
        source = _matching(path, known)
        if source is not None:
            raise _refusal(path, source, option)


def _matching(path, known):
    """The name of the first of ``known`` (``(name, identity)`` pairs) that ``path`` is."""
    real, ident = _identity(path)
    for name, (other_real, other_ident) in known:
        if real == other_real or (ident is not None and ident == other_ident):
            return name
    return None


@contextlib.contextmanager
def protecting(inputs):
    """Refuse, while the block runs, every write through this module onto one of the inputs.

    As `check_not_inputs` does before the work; blocks may nest.

    Parameters
    ----------
    inputs : iterable of path-like
        The files the running command reads.

    Yields
    ------
    None
        The block runs with the inputs protected.
    """
    known = [(str(path), _identity(path)) for path in inputs]
    _PROTECTED.append(known)
    try:
        yield
    finally:
        _PROTECTED.remove(known)


def _check_protected(path):
    for known in _PROTECTED:
        source = _matching(path, known)
        if source is not None:
            raise _refusal(path, source)


def _limit(folder, name, default):
    try:
        return os.pathconf(folder, name)
    except (OSError, ValueError, AttributeError):
        return default


def check_name(path, option=None):
    """Refuse a path whose name the file system cannot hold.

    A part longer than its NAME_MAX (255 bytes on most), the whole longer than its PATH_MAX
    (4096), or a NUL character.

    Parameters
    ----------
    path : str or path-like
        The output's path.
    option : str or None
        The option that names it (``--csv``), for the message.

    Returns
    -------
    str or path-like
        ``path``.

    Raises
    ------
    SkylightError
        For such a name.
    """
    text = os.fspath(path)
    named = f"{option} " if option else ""
    shown = text if len(text) <= 60 else text[:28] + "..." + text[-28:]
    if "\0" in text:
        raise SkylightError(f"{named}{shown!r}: a file name cannot hold a NUL character; "
                            "choose another name")
    folder = _existing_folder(Path(text))
    name_max = _limit(folder, "PC_NAME_MAX", 255) or 255
    path_max = _limit(folder, "PC_PATH_MAX", 4096) or 4096
    longest = max((len(os.fsencode(part)) for part in Path(text).parts), default=0)
    if longest > name_max or len(os.fsencode(os.path.abspath(text))) >= path_max:
        raise SkylightError(f"{named}{name_too_long(text, name_max, path_max)}")
    return path


def name_too_long(path, name_max=255, path_max=4096):
    """The line for a path too long for the file system (shortened to show).

    Parameters
    ----------
    path : str or bytes or path-like or None
        The path.
    name_max : int
        Most bytes a name may hold.
    path_max : int
        Most bytes a path may hold.

    Returns
    -------
    str
        One line, saying the limits.
    """
    text = os.fsdecode(path) if path is not None else "a path given"
    shown = text if len(text) <= 60 else text[:28] + "..." + text[-28:]
    return (f"{shown}: the name is too long for the file system (at most {name_max} bytes a "
            f"name, {path_max} a path); choose a shorter one")


def _existing_folder(path):
    """The nearest folder above ``path`` that exists (the current folder at worst)."""
    for folder in path.absolute().parents:
        try:
            if folder.is_dir():
                return folder
        except OSError:
            continue
    return Path(".")


def check_writable(path, overwrite=False, new_folder=False):
    """Refuse an output path that may not be written.

    Its folder must exist, no file or folder be in the way (without ``overwrite``), and it may
    name no input of the running command (`protecting`). With ``new_folder`` a missing folder is
    allowed where its own parent exists: the writer makes it (`make_folder`) when it writes.

    Parameters
    ----------
    path : str or path-like
        The output's path.
    overwrite : bool
        Allow replacing an existing file.
    new_folder : bool
        Allow a folder that the writer will make.

    Returns
    -------
    pathlib.Path
        The path.

    Raises
    ------
    SkylightError
        For a name the file system cannot hold, an input, a folder in the way, an existing file
        (without ``overwrite``), or a folder that is missing or not writable.
    """
    path = Path(check_name(path))
    _check_protected(path)
    if path.is_dir():
        raise SkylightError(f"{path} is a folder; give the name of a file to write")
    if path.exists() and not overwrite:
        raise SkylightError(f"{path} already exists; choose another name or allow overwriting")
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        if new_folder:
            check_new_folder(folder)
            return path
        raise SkylightError(f"output folder {folder} does not exist; create it first")
    if not os.access(folder, os.W_OK):
        raise SkylightError(f"output folder {folder} is not writable; choose another one")
    return path


def check_new_folder(folder):
    """Refuse an output folder that neither exists nor can be made.

    It can be made when its parent exists, is a folder and is writable: a folder is made one
    level deep, never a whole missing path.

    Parameters
    ----------
    folder : str or path-like
        The output folder.

    Returns
    -------
    pathlib.Path
        The folder.

    Raises
    ------
    SkylightError
        For a file in the way, or a parent that is missing or not writable.
    """
    folder = Path(folder)
    if folder.is_dir():
        return folder
    if folder.exists():
        raise SkylightError(f"{folder} exists and is not a folder; give a folder for the outputs")
    parent = folder.parent if str(folder.parent) else Path(".")
    if not parent.is_dir():
        raise SkylightError(f"output folder {folder} cannot be made: {parent} does not exist; "
                            "create it first or give another folder")
    if not os.access(parent, os.W_OK):
        raise SkylightError(f"output folder {folder} cannot be made in {parent} (not "
                            "writable); choose another one")
    return folder


def make_folder(folder):
    """Make an output folder when it is missing (its parent must exist).

    Parameters
    ----------
    folder : str or path-like
        The output folder.

    Returns
    -------
    pathlib.Path
        The folder.

    Raises
    ------
    SkylightError
        For what `check_new_folder` refuses.
    """
    folder = check_new_folder(folder)
    with contextlib.suppress(FileExistsError):
        folder.mkdir()
    return folder


@contextlib.contextmanager
def atomic_path(path, overwrite=False):
    """A temporary path in the target's folder, renamed onto the target on success.

    The temporary name keeps the target's suffix so that writers that choose a format by
    extension (OpenImageIO, Blender) still work. On any exception the temporary file is removed
    and the target is left as it was.

    Parameters
    ----------
    path : str or path-like
        The target.
    overwrite : bool
        Allow replacing an existing file; without it the finished file is put in place by a hard
        link, which fails when the name appeared meanwhile.

    Yields
    ------
    pathlib.Path
        The temporary file to write.

    Raises
    ------
    SkylightError
        For what `check_writable` refuses, or a name that appeared while it was written.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> with atomic_path(folder / "lux.txt") as tmp:
    ...     _ = tmp.write_text("512")
    >>> (folder / "lux.txt").read_text(), sorted(p.name for p in folder.iterdir())
    ('512', ['lux.txt'])
    """
    path = check_writable(path, overwrite)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix, dir=path.parent)
    os.close(fd)
    os.chmod(tmp, _new_file_mode())
    try:
        yield Path(tmp)
        with open(tmp, "rb+") as handle:
            os.fsync(handle.fileno())
        place(tmp, path, overwrite)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def place(tmp, path, overwrite=False):
    """Give a finished file its name in the same folder.

    Parameters
    ----------
    tmp : str or path-like
        The finished file.
    path : str or path-like
        Its name.
    overwrite : bool
        Replace what is there; without it the name must still be free.

    Raises
    ------
    SkylightError
        When the name is an input of the running command, or (without ``overwrite``) exists by
        now.
    """
    path = Path(path)
    _check_protected(path)
    if overwrite:
        os.replace(tmp, path)
        return
    try:
        os.link(tmp, path)  # refused when the name exists
    except FileExistsError:
        raise _appeared(path) from None
    except OSError:  # a file system without hard links (FAT, some network shares)
        if path.exists():
            raise _appeared(path) from None
        os.rename(tmp, path)
        return
    os.unlink(tmp)


def move_into_place(staging, out, names, overwrite=False):
    """Move the outputs written in a staging folder into their destination (same file system).

    Without ``overwrite`` nothing is moved when any of them exists in ``out`` (a file that
    appeared there during the job).

    Parameters
    ----------
    staging : str or path-like
        The staging folder.
    out : str or path-like
        The destination folder.
    names : iterable of str
        The outputs' names; those not written are skipped.
    overwrite : bool
        Allow replacing files in ``out``.

    Returns
    -------
    list of str
        The paths moved.

    Raises
    ------
    SkylightError
        When an output exists in ``out`` (without ``overwrite``): nothing is moved, the outputs
        are kept in ``staging``.
    """
    staging, out = Path(staging), Path(out)
    ready = [name for name in names if (staging / name).exists()]
    appeared = [] if overwrite else [name for name in ready if (out / name).exists()]
    moved = []
    for name in ready if not appeared else ():
        try:
            place(staging / name, out / name, overwrite)
        except SkylightError:  # it appeared after the check
            appeared = [name]
            for back in moved:  # ours: back to the staging folder, nothing half moved
                os.replace(out / back, staging / back)
            break
        moved.append(name)
    if appeared:
        raise SkylightError(
            f"{', '.join(appeared)} appeared in {out} during the render and would be "
            f"replaced; nothing was moved, and this render's outputs are kept in {staging}")
    return [str(out / name) for name in moved]


def _appeared(path):
    return SkylightError(f"{path} appeared while it was being written and was kept; choose "
                         "another name or allow overwriting")


def _new_file_mode():
    """The mode an ordinary new file gets (0666 less the umask), not mkstemp's private 0600."""
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


def write_bytes(path, data, overwrite=False):
    """Write bytes to a file atomically.

    Parameters
    ----------
    path : str or path-like
        The file.
    data : bytes
        Its contents.
    overwrite : bool
        Allow replacing an existing file.

    Returns
    -------
    pathlib.Path
        The path written.

    Raises
    ------
    SkylightError
        For what `atomic_path` refuses.
    """
    with atomic_path(path, overwrite) as tmp:
        Path(tmp).write_bytes(data)
    return Path(path)


def write_text(path, text, overwrite=False):
    """Write UTF-8 text to a file atomically.

    A table (``.csv``) is checked to hold no NaN or infinity first (``core.finite``).

    Parameters
    ----------
    path : str or path-like
        The file.
    text : str
        Its contents.
    overwrite : bool
        Allow replacing an existing file.

    Returns
    -------
    pathlib.Path
        The path written.

    Raises
    ------
    SkylightError
        For a non-finite cell in a table, or what `atomic_path` refuses.
    """
    if Path(path).suffix.lower() == ".csv":
        check_csv_text(text, str(path))
    return write_bytes(path, text.encode("utf-8"), overwrite)


def write_json(path, obj, overwrite=False, provenance=None):
    """Write a document as indented JSON to a file atomically.

    A ``core.provenance.Provenance`` goes first, its keys at the top of the document (``obj`` is
    then a dict).

    Parameters
    ----------
    path : str or path-like
        The file.
    obj : object
        A JSON-like tree, with no NaN or infinity.
    overwrite : bool
        Allow replacing an existing file.
    provenance : core.provenance.Provenance or None
        How it was made.

    Returns
    -------
    pathlib.Path
        The path written.

    Raises
    ------
    SkylightError
        For a NaN or an infinity in ``obj`` (``core.finite.json_text``), or what `atomic_path`
        refuses.
    """
    if provenance is not None:
        obj = {**provenance.as_record(), **plain(obj)}
    return write_text(path, json_text(obj, str(path), indent=2, sort_keys=False) + "\n",
                      overwrite)


# -- what went wrong in a write ------------------------------------------------------------------
#: What a user can do about the errors a write meets, by errno.
_WRITE_ADVICE = {
    errno.ENOSPC: "the disk is full: free space on it or choose a folder on another disk",
    errno.EROFS: "the file system is read-only: choose a folder on a writable disk",
    errno.EACCES: "permission denied: make the folder writable or choose another one",
    errno.EPERM: "permission denied: make the folder writable or choose another one",
    errno.ENOTDIR: "a file is in the way where a folder is needed: choose another path",
    errno.EEXIST: "a file is in the way where a folder is needed: choose another path",
    errno.ENAMETOOLONG: "the name is too long: choose a shorter path",
}
if hasattr(errno, "EDQUOT"):
    _WRITE_ADVICE[errno.EDQUOT] = ("the disk quota is used up: free space or choose a folder on "
                                   "another disk")


def write_problem(err, what):
    """One line for an ``OSError`` met while writing: the system's reason and what to do.

    Parameters
    ----------
    err : OSError
        The error.
    what : str or path-like
        What was being written (a path or a description).

    Returns
    -------
    str
        The line.

    Examples
    --------
    >>> import errno
    >>> write_problem(OSError(errno.ENOSPC, "No space left on device"), "out/lux.csv")
    'cannot write out/lux.csv: No space left on device (the disk is full: ...)'
    """
    reason = err.strerror or type(err).__name__
    advice = _WRITE_ADVICE.get(err.errno, "check the disk and the folder's permissions")
    return f"cannot write {what}: {reason} ({advice})"


def write_failure(err, folder, what):
    """The SkylightError for an ``OSError`` met while a job wrote into a folder.

    Parameters
    ----------
    err : OSError
        The error.
    folder : str or path-like
        The job's folder; its outputs are not kept.
    what : str
        What was being written.

    Returns
    -------
    SkylightError
        `write_problem`'s line, saying nothing was kept.
    """
    return SkylightError(f"{write_problem(err, f'{what} in {folder}')}; nothing was kept")


#: Free space [bytes] under which a writer library's failure is taken for a full disk.
LOW_SPACE_BYTES = 1 << 20


def library_write_failure(path, reason):
    """The SkylightError for a writer library's failure on a file.

    OpenImageIO gives text, no errno, and ``path`` is a temporary file, so the message names its
    folder: a full disk or a folder that cannot be written when the system says so, else the
    library's reason.

    Parameters
    ----------
    path : str or path-like
        The file the library failed to write.
    reason : str
        The library's message.

    Returns
    -------
    SkylightError
        The error to raise.
    """
    folder = Path(path).parent
    reason = " ".join(str(reason).split())
    try:
        full = shutil.disk_usage(folder).free < LOW_SPACE_BYTES
    except OSError:
        full = False
    code = errno.ENOSPC if full else (errno.EACCES if not os.access(folder, os.W_OK) else None)
    return write_failure(OSError(code, reason), folder, "a picture")


# -- output folders and staging folders ----------------------------------------------------------
@contextlib.contextmanager
def output_folder(path):
    """Make a job's output folder (and its missing parents), removed again when the job fails.

    When an exception leaves the block, the folders made here are removed if they are still
    empty, so a failed job leaves nothing behind.

    Parameters
    ----------
    path : str or path-like
        The output folder.

    Yields
    ------
    pathlib.Path
        The folder.

    Raises
    ------
    SkylightError
        When the folder cannot be made or is not writable (`write_problem`).
    """
    path = Path(path)
    made = []
    for folder in reversed((path, *path.parents)):
        if folder.is_dir():
            continue
        try:
            folder.mkdir()
        except FileExistsError:
            if not folder.is_dir():
                _remove_empty(made)
                raise SkylightError(f"{folder} is a file, not a folder; give a folder for the "
                                    "outputs") from None
            continue
        except OSError as err:
            _remove_empty(made)
            raise SkylightError(write_problem(err, f"the folder {folder}")) from None
        made.append(folder)
    if not os.access(path, os.W_OK):
        _remove_empty(made)
        raise SkylightError(f"the folder {path} is not writable: make it writable or choose "
                            "another one")
    try:
        yield path
    except BaseException:
        _remove_empty(made)
        raise


def check_free(out, names, overwrite=False):
    """An output folder, checked to hold none of the files a job is about to write.

    Parameters
    ----------
    out : str or path-like
        The output folder (made by :func:`output_folder`).
    names : iterable of str
        The files the job writes into it.
    overwrite : bool
        Allow files that are there already (they are replaced).

    Returns
    -------
    pathlib.Path
        The folder.

    Raises
    ------
    SkylightError
        Naming the files it already holds, unless ``overwrite``.
    """
    out = Path(out)
    clashes = [n for n in names if (out / n).exists()]
    if clashes and not overwrite:
        raise SkylightError(f"{out} already holds {', '.join(clashes)}; choose another folder or "
                            "allow overwriting (--overwrite)")
    return out


def _remove_empty(folders):
    for folder in reversed(folders):
        try:
            folder.rmdir()  # only when empty
        except OSError:
            break


#: The file in a staging folder that its job holds locked while it runs.
STAGING_LOCK = ".skylight-staging.lock"


class Staging:
    """A staging folder of a running job: ``path``; :meth:`keep` leaves it and its files in
    place when the job ends (their move was refused: the user is told where they are)."""

    def __init__(self, path, lock_handle):
        self.path = Path(path)
        self._lock_handle = lock_handle  # open, and locked, while the job runs
        self.kept = False

    def keep(self):
        """Keep the folder and its files when the job ends; no later job removes it."""
        self.kept = True

    def move_into(self, out, names, overwrite=False):
        """:func:`move_into_place` of this folder's ``names`` into ``out``; where the move is
        refused, the folder is kept with the outputs (the message says where they are)."""
        try:
            return move_into_place(self.path, out, names, overwrite)
        except SkylightError:
            self.keep()
            raise


@contextlib.contextmanager
def staging_folder(out, prefix):
    """A new hidden staging folder ``out/PREFIX*`` for a job's outputs, locked while the job runs.

    First the staging folders of the same ``prefix`` left in ``out`` by killed jobs are removed
    (`remove_stale_staging`). When the block ends the folder is removed with whatever is left in
    it, unless ``Staging.keep`` was called: then it stays, unlocked and without its lock file,
    and no later job takes it for a killed job's.

    Parameters
    ----------
    out : str or path-like
        The destination folder, which must exist.
    prefix : str
        The staging folders' name prefix (``.skylight-render-``, say).

    Yields
    ------
    Staging
        The folder and its lock.

    Raises
    ------
    SkylightError
        When the folder cannot be made (`write_failure`).
    """
    remove_stale_staging(out, prefix)
    try:
        path = Path(tempfile.mkdtemp(prefix=prefix, dir=out))
        lock = path / STAGING_LOCK
        handle = open(lock, "w", encoding="ascii")
    except OSError as err:
        raise write_failure(err, out, "a staging folder") from None
    staging = Staging(path, handle)
    try:
        _lock(handle)
        handle.write(f"{os.getpid()}\n")  # written while locked: a free lock with a pid is a
        handle.flush()                      # killed job's (an empty file: one still starting)
        yield staging
    finally:
        # done while the lock is held, so that no other job sees a free lock here; POSIX
        # removes an open file, Windows only once it is closed: hence the second pass
        for _ in range(2):
            if staging.kept:
                with contextlib.suppress(OSError):
                    os.unlink(lock)
            else:
                shutil.rmtree(path, ignore_errors=True)
            handle.close()


def stale_staging(out, prefix):
    """The staging folders of killed jobs, and those nothing tells about.

    Stale: the lock file is free (the job that held it was killed). Unknown: no lock file (kept by
    their job because a move was refused, or left by a release that made no lock), or an empty
    one (a job killed as it started). Folders whose job still runs are in neither.

    Parameters
    ----------
    out : str or path-like
        The destination folder.
    prefix : str
        The staging folders' name prefix.

    Returns
    -------
    stale : list of pathlib.Path
        Folders of killed jobs.
    unknown : list of (pathlib.Path, float)
        Other folders with their age [s].
    """
    stale, unknown = [], []
    out = Path(out)
    if not out.is_dir():
        return stale, unknown
    for path in sorted(out.glob(f"{prefix}*")):
        if not path.is_dir() or path.is_symlink():
            continue
        lock = path / STAGING_LOCK
        try:
            handle = open(lock, "r+", encoding="ascii")
        except OSError:  # no lock file: kept, or from a release that made none
            unknown.append((path, _age_s(path)))
            continue
        with handle:
            try:
                _lock(handle)
            except OSError:
                continue  # its job holds it: running
            if handle.read().strip():
                stale.append(path)  # its job locked it, wrote its pid and is gone
            else:
                unknown.append((path, _age_s(path)))  # a job killed while it started
    return stale, unknown


def _age_s(path):
    try:
        return max(0.0, time.time() - path.stat().st_mtime)
    except OSError:
        return 0.0


def remove_stale_staging(out, prefix):
    """Remove the staging folders of killed jobs (`stale_staging`).

    Parameters
    ----------
    out : str or path-like
        The destination folder.
    prefix : str
        The staging folders' name prefix.

    Returns
    -------
    removed : list of pathlib.Path
        The folders removed.
    unknown : list of (pathlib.Path, float)
        Those left because nothing says their job is gone, with their age [s], for the job to
        name to the user.
    """
    stale, unknown = stale_staging(out, prefix)
    for path in stale:
        shutil.rmtree(path, ignore_errors=True)
    return stale, unknown


def staging_note(out, unknown):
    """One line naming the staging folders left in a destination, for the job's notes.

    Parameters
    ----------
    out : str or path-like
        The destination folder.
    unknown : list of (pathlib.Path, float)
        Folders and their age [s] (`remove_stale_staging`).

    Returns
    -------
    str or None
        The line, ages in hours; None when there are none.
    """
    if not unknown:
        return None
    names = ", ".join(f"{path.name} ({age / 3600:.1f} h old)" for path, age in unknown)
    return (f"{out} holds the staging folder(s) {names} of other jobs (outputs kept after a "
            "clash, or a job killed as it started); move out what you need and remove them")


def _lock(handle):
    """Lock the open file ``handle`` for this process without waiting (OSError when another
    process holds it). The lock goes with the process, however it ends."""
    try:
        import fcntl  # POSIX only
    except ImportError:  # Windows
        import msvcrt  # Windows only

        handle.seek(0)
        msvcrt.locking(handle.fileno(), msvcrt.LK_NBLCK, 1)
        return
    fcntl.flock(handle.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
