//! Particle swarm optimiser. In progress.
