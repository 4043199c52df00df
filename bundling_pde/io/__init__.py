"""Runs and what they leave: solving a scene, sweeps, py-pde trackers, HDF5 storage, playback and pictures."""
