"""The one exception type for errors a user can cause.

Its message says what went wrong and what to do about it. Operators report it with
``self.report({'ERROR'}, str(err))``; the CLI prints it on one line and exits with status 2.
"""


class SkylightError(Exception):
    """A user-correctable problem: bad input, a missing device, an unwritable output."""
