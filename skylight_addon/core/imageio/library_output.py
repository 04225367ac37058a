"""What the C libraries under OpenImageIO print while a damaged picture is read.

libpng ("libpng error: IDAT: ...") and OpenEXR ("(EXR_ERR_BAD_CHUNK_LEADER) ...") write their
complaints straight to the process's standard error (file descriptor 2), beside the error that
OpenImageIO hands back, so a refused picture would print two lines. :func:`held_library_output`
holds file descriptor 2 while a picture is read: when the read fails (the caller raises its
one-line SkylightError, which carries OpenImageIO's own account) the held text is dropped; when
it succeeds the text is written out after all, so nothing another part of the program printed
meanwhile is lost.
"""

import contextlib
import os
import sys
import tempfile


@contextlib.contextmanager
def held_library_output():
    """Hold what is written on file descriptor 2 in the block.

    Dropped when the block raises, written out when it does not (module docstring).

    Yields
    ------
    None
        The block runs with file descriptor 2 on a temporary file.
    """
    sys.stderr.flush()
    try:
        saved = os.dup(2)
    except OSError:  # no standard error to hold (a detached process)
        yield
        return
    failed = False
    with tempfile.TemporaryFile() as held:
        os.dup2(held.fileno(), 2)
        try:
            yield
        except BaseException:
            failed = True
            raise
        finally:
            sys.stderr.flush()
            os.dup2(saved, 2)
            os.close(saved)
            if not failed:
                held.seek(0)
                text = held.read()
                if text:
                    os.write(2, text)
