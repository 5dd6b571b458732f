"""Ranges of the plant node's run parameters, kept in one place: the node declares them and
the scenario check (``biped_bringup.scenario``) refuses a scenario outside them before any
node starts, so the two cannot disagree."""

#: control_period [s]: 10 us to 100 ms, 100 kHz to 10 Hz.
CONTROL_PERIOD = (1e-5, 0.1)
#: duration [s] of sim time.
DURATION = (1e-3, 1e5)
