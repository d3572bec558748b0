"""Periodic orbits of the autonomous hybrid system: shooting and Floquet multipliers, their
continuation in a parameter, brute-force bifurcation diagrams and Lyapunov exponents."""
