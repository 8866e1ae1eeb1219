"""Algorithms that solve formulations: distances, planners, closed-loop simulation."""
