"""Ranges of the leader node's impedance parameters, kept in one place: the node declares
them and the scenario check (``biped_bringup.scenario``) refuses a scenario outside them
before any node starts, so the two cannot disagree."""

#: stiffness K_L [N/m] and damping N_L [N s/m].
GAIN = (0.0, 1e4)
