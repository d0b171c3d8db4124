"""Simulation: controllers, trajectories, plants (our model, MuJoCo), the one sample-and-hold loop,
its results, and linearization."""
