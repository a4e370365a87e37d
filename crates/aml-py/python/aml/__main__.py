"""``python -m aml sweep PROGRAM ...``: what ``aml sweep`` hands over for the Ray backend,
``--plot`` and Parquet output (``aml sweep --help`` for the options)."""

import sys

from .sweep import _main

if __name__ == "__main__":
    if sys.argv[1:2] != ["sweep"]:
        print("usage: python -m aml sweep PROGRAM [options]  (see aml sweep --help)", file=sys.stderr)
        sys.exit(2)
    sys.exit(_main(sys.argv[2:]))
