"""slosh-cosim: vehicle-fluid co-simulation of partially filled tank trucks.

Frames and units (see README "Conventions"): ISO 8855 vehicle axes (x forward, y left,
z up), roll positive when the right side goes down, SI units, radians.
"""

__version__ = "0.1.0"
