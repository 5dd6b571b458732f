"""Middleware-free core of the leader: intended trajectory and impedance (paper eq. 2)."""
