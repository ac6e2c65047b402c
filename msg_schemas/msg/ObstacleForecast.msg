# Forecast of one moving obstacle, published by obstacle_forecaster on /<id>/forecast (and, with every
# other obstacle of a refit round, in ObstacleForecastArray on ~/forecasts).
# Positions are in header.frame_id (the frame of the input poses), metres; no transform is applied.
# Every number is finite. At most 200 steps and 5 hypotheses: the serialized size stays under 64 KiB.

# Values of `status`.
uint8 STATUS_OK = 0
uint8 STATUS_FALLBACK_HOLD = 1
uint8 STATUS_FALLBACK_CONSTANT_VELOCITY = 2
uint8 STATUS_FALLBACK_CONSTANT_ACCELERATION = 3
uint8 STATUS_INSUFFICIENT_DATA = 4
uint8 STATUS_STALE = 5
uint8 STATUS_DIVERGED = 6
uint8 STATUS_FALLBACK_IMM = 7

# Largest number of steps and of hypotheses a message carries.
uint16 MAX_STEPS = 200
uint8 MAX_HYPOTHESES = 5

# stamp: time of the newest input sample, which is also the time of the state below;
# frame_id: the input's frame.
std_msgs/Header header
# Obstacle id (the input topic without a trailing /pose, or the obstacle_ids parameter).
string obstacle_id
# One of the STATUS_* values, and its name (ok, fallback_hold, fallback_cv, fallback_ca,
# fallback_imm, insufficient_data, stale, diverged).
uint8 status
string status_text
# Radius of the obstacle's body, m (the obstacle_radii parameter, per id). Keep-out distance = radius
# plus the uncertainty region of the step.
float64 radius

# Estimated state at header.stamp: position (m) and velocity (m/s), with their joint 6x6 covariance,
# row-major over (x, y, z, vx, vy, vz): m^2, m^2/s, m^2/s^2.
geometry_msgs/Point position
geometry_msgs/Vector3 velocity
float64[36] state_covariance

# Step between forecast steps; the first step is one time_step after header.stamp.
builtin_interfaces/Duration time_step
# The forecast, one entry per step (empty when status is stale or insufficient_data).
ForecastStep[] steps
# The candidate paths the forecast is made of, with their weights (summing to 1), most weighted
# first; at most MAX_HYPOTHESES. Empty when the forecast is a single path.
ForecastHypothesis[] hypotheses
