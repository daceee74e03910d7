"""Run every benchmark module in this package and print a results table."""

import importlib
import pkgutil
import sys

import benchmarks
from benchmarks import format_table


def main() -> int:
    rows = []
    for m in sorted(pkgutil.iter_modules(benchmarks.__path__), key=lambda m: m.name):
        if m.name.startswith("_"):
            continue
        mod = importlib.import_module(f"benchmarks.{m.name}")
        if hasattr(mod, "run"):
            print(f"running benchmarks.{m.name} ...", file=sys.stderr, flush=True)
            rows.extend(mod.run())
    print(format_table(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
