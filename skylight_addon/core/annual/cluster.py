"""The annual job's Dask cluster, checked before it is used: the scheduler's address, that a
Dask scheduler answers there within the connect timeout, and how many local workers this
machine can run.

A Dask scheduler speaks first on a new connection: its handshake is a TCP frame whose first
8 bytes give the length of what follows (``distributed.comm.tcp``). :func:`probe_scheduler`
reads those 8 bytes, within the timeout, before Dask is given the address: a listener that
says nothing fails within the timeout instead of hanging the job, and a server of another
protocol (HTTP, SSH) is refused without Dask reading its bytes as a frame length of exabytes.
"""

import ipaddress
import os
import re
import socket
import struct
import time

from ..errors import SkylightError
from ..image_limits import check_samples, check_seed
from ..limits import require_number, require_whole

#: Schemes a scheduler is reached by (Dask's TCP and TLS comms).
SCHEMES = ("tcp", "tls")
#: Default connect timeout [s], and the range --connect-timeout takes [s].
CONNECT_TIMEOUT_S = 20.0
CONNECT_TIMEOUT_RANGE_S = (0.1, 600.0)
#: The largest handshake frame a scheduler sends first [bytes] (a few hundred in practice).
MAX_HANDSHAKE_BYTES = 1 << 20
#: Memory one local worker needs [bytes]: the bpy module alone takes about 350 MiB resident
#: (measured: ``import bpy`` and an empty scene, Blender 5.3), plus the scene, the bake's
#: textures and the Dask worker.
WORKER_MEMORY_BYTES = 1 << 30

_EXAMPLE = "e.g. tcp://10.0.0.5:8786"
_LABEL = re.compile(r"^[A-Za-z0-9](?:[A-Za-z0-9-]{0,61}[A-Za-z0-9])?$")


def _refused(text, why):
    shown = text if len(text) <= 60 else text[:57] + "..."
    return SkylightError(f"--scheduler {shown!r}: {why}; give a Dask scheduler's address "
                         f"tcp://HOST:PORT or tls://HOST:PORT, {_EXAMPLE}")


def parse_scheduler(text):
    """The scheduler address ``text`` checked: ``(scheme, host, port)``.

    Parameters
    ----------
    text : str
        ``tcp://HOST:PORT``, ``tls://HOST:PORT`` or ``HOST:PORT`` (TCP); HOST a host name, an
        IPv4 address or an IPv6 address in brackets; PORT 1 to 65535.

    Returns
    -------
    scheme : str
        ``tcp`` or ``tls``.
    host : str
        The host name or address (an IPv6 address without its brackets).
    port : int
        1..65535.

    Raises
    ------
    SkylightError
        Another scheme (``inproc://``, ``gopher://``), no host, no port or a port outside
        the range: one line with an example.

    Examples
    --------
    >>> parse_scheduler("tls://[::1]:8786"), parse_scheduler("cluster.local:8786")
    (('tls', '::1', 8786), ('tcp', 'cluster.local', 8786))
    """
    text = str(text)
    if not text.strip():
        raise _refused(text, "no address")
    scheme, sep, rest = text.strip().partition("://")
    if not sep:
        scheme, rest = "tcp", text.strip()
    scheme = scheme.lower()
    if scheme not in SCHEMES:
        raise _refused(text, f"the scheme {scheme}:// is not one a scheduler is reached by "
                       "(tcp:// or tls://)")
    if rest.startswith("["):
        host, close, port = rest[1:].partition("]")
        if not close or not port.startswith(":"):
            raise _refused(text, "an IPv6 address is written [ADDRESS]:PORT")
        port = port[1:]
        try:
            ipaddress.IPv6Address(host)
        except ValueError:
            raise _refused(text, f"[{host}] is no IPv6 address") from None
    else:
        host, colon, port = rest.rpartition(":")
        if not colon:
            raise _refused(text, "no port")
        if not _is_host(host):
            raise _refused(text, f"{host or 'an empty host'!r} is no host name or address")
    if not (port.isascii() and port.isdigit()) or len(port) > 5:
        raise _refused(text, f"the port {port or '(none)'!r} is no number")
    try:
        port = require_whole(port, "port", 1, 65535)
    except SkylightError:
        raise _refused(text, f"the port {port} is outside 1 to 65535") from None
    return scheme, host, port


def _is_host(host):
    """A host name of RFC 1123 labels (its last label not all digits), or an IPv4 address."""
    if not host or len(host) > 253:
        return False
    try:
        ipaddress.IPv4Address(host)
        return True
    except ValueError:
        pass
    labels = host.split(".")
    return all(_LABEL.match(label) for label in labels) and not labels[-1].isdigit()


def address_text(scheme, host, port):
    """The address as Dask takes it.

    Parameters
    ----------
    scheme : str
        ``tcp`` or ``tls``.
    host : str
        A host name or address; an IPv6 address is put in brackets.
    port : int
        The port.

    Returns
    -------
    str
        ``SCHEME://HOST:PORT``.

    Examples
    --------
    >>> address_text("tcp", "::1", 8786)
    'tcp://[::1]:8786'
    """
    shown = f"[{host}]" if ":" in host else host
    return f"{scheme}://{shown}:{port}"


def check_connect_timeout(value):
    """``--connect-timeout`` checked (``CONNECT_TIMEOUT_RANGE_S``).

    Parameters
    ----------
    value : float or str
        The time given [s].

    Returns
    -------
    float
        The time [s].

    Raises
    ------
    SkylightError
        Not a number in range.
    """
    return require_number(value, "--connect-timeout", *CONNECT_TIMEOUT_RANGE_S, "s")


def probe_scheduler(text, timeout_s=CONNECT_TIMEOUT_S):
    """Check that a Dask scheduler answers at an address within a timeout.

    Connects, and for TCP reads the first 8 bytes of the scheduler's handshake (module
    docstring), all within ``timeout_s``; the connection is then closed.

    Parameters
    ----------
    text : str
        The address (`parse_scheduler`).
    timeout_s : float
        The time allowed [s] (``CONNECT_TIMEOUT_RANGE_S``).

    Returns
    -------
    str
        The address as Dask takes it (`address_text`).

    Raises
    ------
    SkylightError
        The address is refused (:func:`parse_scheduler`), nothing listens there, nothing
        answers within the timeout, or what answers is no Dask scheduler.
    """
    scheme, host, port = parse_scheduler(text)
    timeout_s = check_connect_timeout(timeout_s)
    address = address_text(scheme, host, port)
    deadline = time.monotonic() + timeout_s
    try:
        with socket.create_connection((host, port), timeout=timeout_s) as sock:
            if scheme == "tcp":
                header = _receive(sock, 8, deadline)
                if header is None:
                    raise SkylightError(f"--scheduler {address}: nothing answered as a Dask "
                                        f"scheduler within {timeout_s:g} s; check the address "
                                        "and that the scheduler runs (or raise "
                                        "--connect-timeout)")
                (length,) = struct.unpack("<Q", header)
                if not 0 < length <= MAX_HANDSHAKE_BYTES:
                    raise SkylightError(f"--scheduler {address}: the server there is no Dask "
                                        "scheduler (its first bytes are no Dask handshake); "
                                        "check the address and the port")
    except socket.timeout:
        raise SkylightError(f"--scheduler {address}: no connection within {timeout_s:g} s; "
                            "check the address, the port and the network") from None
    except OSError as err:
        raise SkylightError(f"--scheduler {address}: cannot connect ({err.strerror or err}); "
                            "check the address and that the scheduler runs") from None
    return address


def _receive(sock, count, deadline):
    """``count`` bytes from ``sock`` before ``deadline`` (time.monotonic), or None: nothing
    more came in time, or the other side closed."""
    data = b""
    while len(data) < count:
        left = deadline - time.monotonic()
        if left <= 0:
            return None
        sock.settimeout(left)
        try:
            chunk = sock.recv(count - len(data))
        except socket.timeout:
            return None
        if not chunk:
            return None
        data += chunk
    return data


def machine_workers(memory_bytes=None, cores=None):
    """The local workers this machine can run.

    One per core (two on a single core, so that a lost worker's batch can run again on the
    other), and one per :data:`WORKER_MEMORY_BYTES` of the memory available now; at least 1.

    Parameters
    ----------
    memory_bytes : int or None
        The memory available [bytes]; None asks the system (`available_memory_bytes`).
    cores : int or None
        The cores; None asks the system.

    Returns
    -------
    int
        The workers.

    Examples
    --------
    >>> machine_workers(memory_bytes=64 * WORKER_MEMORY_BYTES, cores=8)
    8
    >>> machine_workers(memory_bytes=3 * WORKER_MEMORY_BYTES, cores=1)
    2
    """
    cores = (os.cpu_count() or 1) if cores is None else cores
    memory_bytes = available_memory_bytes() if memory_bytes is None else memory_bytes
    return max(1, min(max(int(cores), 2), int(memory_bytes // WORKER_MEMORY_BYTES)))


def available_memory_bytes():
    """The memory available for new processes [bytes].

    From psutil, which Dask needs; the system's free pages without it.

    Returns
    -------
    int
        [bytes]; ``WORKER_MEMORY_BYTES`` when neither can tell.
    """
    try:
        import psutil  # optional: a dependency of dask.distributed, which the job needs

        return int(psutil.virtual_memory().available)
    except ImportError:
        try:
            return int(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
        except (OSError, ValueError, AttributeError):
            return WORKER_MEMORY_BYTES


def check_workers(value):
    """``--workers`` checked against this machine (`machine_workers`).

    Parameters
    ----------
    value : int or str
        The workers given.

    Returns
    -------
    int
        The count.

    Raises
    ------
    SkylightError
        Not a whole number from 1 to what the machine runs, naming its cores and memory.
    """
    limit = machine_workers()
    cores = os.cpu_count() or 1
    memory = available_memory_bytes()
    try:
        return require_whole(value, "--workers", 1, limit)
    except SkylightError:
        raise SkylightError(
            f"--workers {value}: this machine runs at most {limit} local worker(s) ({cores} "
            f"cores, {memory / 2**30:.1f} GiB available, each worker a Blender of about "
            f"{WORKER_MEMORY_BYTES / 2**30:g} GiB); give --workers from 1 to {limit}, or "
            "--scheduler for a larger cluster") from None



def check_job_options(samples, seed, workers=None, scheduler=None,
                      connect_timeout_s=CONNECT_TIMEOUT_S):
    """The annual job's numbers and cluster options, checked before anything starts.

    As ``render`` checks its own (``core.image_limits``). The scheduler is not contacted here
    (:func:`probe_scheduler` does).

    Parameters
    ----------
    samples : int
        Samples per sensor.
    seed : int
        The Cycles seed.
    workers : int or None
        Local workers (`check_workers`).
    scheduler : str or None
        A Dask scheduler's address (`parse_scheduler`).
    connect_timeout_s : float
        The time allowed to reach the scheduler [s].

    Returns
    -------
    tuple
        (samples, seed, workers, scheduler as (scheme, host, port) or None, connect timeout
        [s]).

    Raises
    ------
    SkylightError
        For both ``workers`` and ``scheduler``, or a value out of its range.
    """
    if workers is not None and scheduler is not None:
        raise SkylightError("--workers sizes the local cluster; a cluster at --scheduler has "
                            "its own workers: give one or the other")
    samples = check_samples(samples)
    seed = check_seed(seed)
    workers = None if workers is None else check_workers(workers)
    address = None if scheduler is None else parse_scheduler(scheduler)
    return samples, seed, workers, address, check_connect_timeout(connect_timeout_s)
