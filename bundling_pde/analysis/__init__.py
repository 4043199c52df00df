"""What states and branches mean: diagnostics, continuation and folds, stability of the paper's ansatz, asymptotics and the toy and tip models, SI units."""
