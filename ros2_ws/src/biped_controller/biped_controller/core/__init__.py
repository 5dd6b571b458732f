"""
Middleware-free core of the HZD + arm impedance controller (paper section III).

Imports numpy, scipy and pinocchio only; the ROS node wraps it.
"""
