# The default gait library: follow and its siblings at other speeds, slowest first
# (biped_controller/core/schedule.py: the law moves along it at every impact).
format: biped-gait-library/1
name: follow_library
gaits: [follow_0.35, follow, follow_0.80, follow_1.00]
start: follow
hysteresis: 0.2
