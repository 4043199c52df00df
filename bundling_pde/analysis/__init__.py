"""What states and branches mean: diagnostics, continuation and folds, stability of the paper's ansatz, asymptotics and the toy and tip models, SI units."""

# the names of the former module bundling_pde.analysis (now .asymptotics)
from .asymptotics import *  # noqa: F403
from .asymptotics import __all__  # noqa: F401
