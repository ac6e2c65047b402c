# One candidate path behind an ObstacleForecast, with its weight in the forecast.

# Values of `kind`.
uint8 KIND_MODEL = 0
uint8 KIND_CONSTANT_VELOCITY = 1
uint8 KIND_CONSTANT_ACCELERATION = 2
uint8 KIND_STILL = 3

# Which candidate: the identified model, least-squares constant velocity or constant acceleration
# over the recent samples, or the current position held.
uint8 kind
# Its weight in the forecast, 0..1.
float64 weight
# Its positions at the forecast's step stamps, m.
geometry_msgs/Point[] positions
