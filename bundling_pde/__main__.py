"""``python -m bundling_pde``: the ``bundling-pde`` command line."""

import sys

from .cli import main

sys.exit(main())
