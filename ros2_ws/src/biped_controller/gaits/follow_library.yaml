# A gait library: follow and its siblings from 0.20 to 1.0 m/s, slowest first
# (biped_controller/core/schedule.py: the law moves along it at every impact). Opt-in:
# `gait: follow_library`; the default gait is follow.
format: biped-gait-library/1
name: follow_library
gaits: [follow_0.20, follow_0.22, follow_0.25, follow_0.28, follow_0.32, follow_0.35, follow,
        follow_0.80, follow_1.00]
start: follow
hysteresis: 0.2
