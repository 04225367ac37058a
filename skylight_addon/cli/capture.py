"""``skylight capture``: being written (devices issue)."""

from ..core.errors import SkylightError


def add_parser(subparsers):
    parser = subparsers.add_parser("capture", help="(in progress)")
    parser.set_defaults(func=run)


def run(args):
    raise SkylightError("skylight capture is not finished yet in this checkout")
