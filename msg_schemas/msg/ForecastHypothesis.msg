# One candidate path behind an ObstacleForecast, with its weight in the forecast.

# Values of `kind`.
uint8 KIND_MODEL = 0
uint8 KIND_CONSTANT_VELOCITY = 1
uint8 KIND_CONSTANT_ACCELERATION = 2
uint8 KIND_STILL = 3
uint8 KIND_IMM = 4

# Which candidate: the identified model; constant velocity (a least-squares line over the recent
# samples, or a constant-velocity Kalman filter run on them where that forecasts better); constant
# acceleration (a least-squares parabola over the recent samples, or where no parabola fits them and
# it forecasts better, the cubic through the newest four samples); the current position held; or the
# interacting-multiple-model filter (constant velocity, constant acceleration and coordinated turn)
# run on the same samples.
uint8 kind
# Its weight in the forecast, 0..1.
float64 weight
# Its positions at the forecast's step stamps, m.
geometry_msgs/Point[] positions
