# How a forecast was made, published on ~/debug beside each /<id>/forecast (same header and id).

std_msgs/Header header
string obstacle_id
# The forecast's status (ObstacleForecast.STATUS_*).
uint8 status
# Number of ensemble members behind the spread (1 for single-model fallbacks).
uint32 member_count
# Length of the fitted window, s, and the number of samples in it.
float64 window_length
uint32 window_samples
# Weight of the identified model in the forecast, 0..1.
float64 model_weight
# Selected sparse-regression threshold tau and SR3 relaxation nu (0 when no model was identified).
float64 tau
float64 nu
# The identified model as equations, one per line (empty for fallbacks); truncated to 4 KiB.
string model
# Wall-clock time the refit took, s.
float64 fit_time
