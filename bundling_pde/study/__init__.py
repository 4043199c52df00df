"""Studies: parameter sweeps of steady states (locally or on a Dask cluster), built on :mod:`bundling_pde.solve`."""
