# The default controller's gaits: follow and its slower siblings from 0.20 m/s, slowest
# first (biped_controller/core/schedule.py: the law moves along them at every impact, at
# most half a gait a step). Faster leaders are followed on follow itself, whose answer to a
# forward pull is the faster stride.
format: biped-gait-library/1
name: follow_library
gaits: [follow_0.20, follow_0.22, follow_0.28, follow_0.35, follow]
start: follow
hysteresis: 0.2
max_move: 0.5
