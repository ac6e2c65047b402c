# One candidate path behind an ObstacleForecast, with its weight in the forecast.

# Values of `kind`.
uint8 KIND_MODEL = 0
uint8 KIND_CONSTANT_VELOCITY = 1
uint8 KIND_CONSTANT_ACCELERATION = 2
uint8 KIND_STILL = 3
uint8 KIND_IMM = 4

# Which candidate: the identified model, least-squares constant velocity or constant acceleration
# over the recent samples, the current position held, or the interacting-multiple-model filter
# (constant velocity, constant acceleration and coordinated turn) run on the same samples.
uint8 kind
# Its weight in the forecast, 0..1.
float64 weight
# Its positions at the forecast's step stamps, m.
geometry_msgs/Point[] positions
