# A gait library: follow and its slower siblings from 0.20 m/s, slowest first
# (biped_controller/core/schedule.py: the law moves along it at every impact). Faster
# leaders are followed on follow itself, as the default does. Opt-in: `gait: follow_library`;
# the default gait is follow.
format: biped-gait-library/1
name: follow_library
gaits: [follow_0.20, follow_0.22, follow_0.28, follow_0.35, follow]
start: follow
hysteresis: 0.2
