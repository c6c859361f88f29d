"""Legs: the Pinocchio model of a robot leg, loaded from a URDF, a model or example-robot-data."""
