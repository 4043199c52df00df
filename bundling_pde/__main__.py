"""``python -m bundling_pde``: the ``bundling-pde`` command line."""

from .cli import entry

entry()
