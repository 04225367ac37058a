"""Run every ``benchmarks/bench_*.py`` (``make bench``), or the ones named: ``python -m benchmarks solar``.

Each module has ``main()``, which measures skylight and its peer in the same run and prints
one line per comparison with both times and their ratio.
"""

import importlib
import pkgutil
import sys
from pathlib import Path


def main(argv):
    here = Path(__file__).resolve().parent
    sys.path.insert(0, str(here.parent))
    names = sorted(m.name for m in pkgutil.iter_modules([str(here)]) if m.name.startswith("bench_"))
    wanted = [f"bench_{n}" for n in argv] or names
    for name in wanted:
        if name not in names:
            raise SystemExit(f"no benchmark {name}; have: {', '.join(names)}")
        print(f"== {name}", flush=True)
        importlib.import_module(f"benchmarks.{name}").main()


if __name__ == "__main__":
    main(sys.argv[1:])
