# Forecast of one moving obstacle, published by obstacle_forecaster on /<id>/forecast.
# Positions are in header.frame_id (the frame of the input poses), metres; no transform is applied.
# Every number is finite. Serialized size is well under 64 KiB (at most 200 steps, model <= 4 KiB).

# Values of `status`.
uint8 STATUS_OK = 0
uint8 STATUS_FALLBACK_HOLD = 1
uint8 STATUS_FALLBACK_CONSTANT_VELOCITY = 2
uint8 STATUS_FALLBACK_CONSTANT_ACCELERATION = 3
uint8 STATUS_INSUFFICIENT_DATA = 4
uint8 STATUS_STALE = 5
uint8 STATUS_DIVERGED = 6

# stamp: time of the newest input sample the forecast starts from; frame_id: the input's frame.
std_msgs/Header header
# Obstacle id (the input topic without a trailing /pose, or the obstacle_ids parameter).
string obstacle_id
# One of the STATUS_* values, and its name (ok, fallback_hold, fallback_cv, fallback_ca,
# insufficient_data, stale, diverged).
uint8 status
string status_text
# Step between forecast poses.
builtin_interfaces/Duration time_step
# Absolute time of each forecast pose (one time_step apart, the first one step after header.stamp).
builtin_interfaces/Time[] stamps
# Median forecast position at each stamp (orientation is identity: only positions are forecast).
geometry_msgs/Pose[] poses
# Per-step 3x3 position covariance of the ensemble members, row-major, 9 values per pose, m^2.
float64[] position_covariance
# Per-step radius around the median of the 50 % / 90 % band, m: the larger of the members' radius
# and the 50 % / 90 % quantile of the recent errors observed at that lead (a prior from the members
# or the fit's noise level until 5 errors are known).
float64[] band50_radius
float64[] band90_radius
# Number of ensemble members behind the spread (1 for single-model fallbacks).
uint32 member_count
# Length of the fitted window, s, and the number of samples in it.
float64 window_length
uint32 window_samples
# Selected sparse-regression threshold tau and SR3 relaxation nu (0 when no model was identified).
float64 tau
float64 nu
# The identified model as equations, one per line (empty for fallbacks); truncated to 4 KiB.
string model
# Wall-clock time the refit took, s.
float64 fit_time
