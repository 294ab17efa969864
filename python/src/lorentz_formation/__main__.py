"""`python -m lorentz_formation`: see `lorentz_formation.cli`."""

import sys

from .cli import main

# Guarded: Dask's worker processes (multiprocessing spawn) import the parent's main module too.
if __name__ == "__main__":
    sys.exit(main())
