"""Middleware-free core of the biped plant: flow, guard, impact, ground reaction, checks.

Imports numpy, scipy and pinocchio only; the ROS node wraps it.
"""
