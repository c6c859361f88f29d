"""Simulation: references, faults, disturbances, the plant(s) and the closed loop, results."""
