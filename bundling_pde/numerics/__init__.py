"""Numerics that know nothing about filaments: the Rosenbrock-W solver, the factorisation of shifted Jacobians, sparse assembly, Newton's method."""
