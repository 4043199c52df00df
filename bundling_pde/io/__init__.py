"""Runs and what they leave: the summary of a state, py-pde trackers, HDF5 storage, playback and pictures."""
