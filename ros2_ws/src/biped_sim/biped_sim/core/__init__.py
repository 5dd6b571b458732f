"""
Middleware-free core of the biped plant.

Flow, guard, impact, ground reaction, the constraints' margins and the checks on them.

Imports numpy, scipy and pinocchio only; the ROS node wraps it.
"""
