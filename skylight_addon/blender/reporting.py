"""How the operators report user errors: a ``SkylightError`` becomes ``self.report({'ERROR'}, ...)``
and ``{'CANCELLED'}`` (DESIGN.md); anything else is a bug and keeps its traceback.

Blender checks the argument count of ``execute`` (self, context), ``invoke`` and ``modal``
(self, context, event), so :func:`reports_errors` keeps the wrapped method's own count.
"""

import functools

from ..core.errors import SkylightError


def report_error(operator, err):
    """Report ``err`` as the operator's ERROR and return ``{'CANCELLED'}``."""
    operator.report({"ERROR"}, str(err))
    return {"CANCELLED"}


def reports_errors(method):
    """Decorate an operator's ``execute`` or ``invoke``: a SkylightError it raises is reported
    (:func:`report_error`) and the operator returns ``{'CANCELLED'}``."""
    if method.__code__.co_argcount == 2:
        @functools.wraps(method)
        def wrapper(self, context):
            try:
                return method(self, context)
            except SkylightError as err:
                return report_error(self, err)
    else:
        @functools.wraps(method)
        def wrapper(self, context, event):
            try:
                return method(self, context, event)
            except SkylightError as err:
                return report_error(self, err)
    return wrapper
