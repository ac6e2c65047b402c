# One step of an ObstacleForecast. Units: m, m/s, m^2; frame: the forecast's header.frame_id.

# Absolute time of this step.
builtin_interfaces/Time stamp
# Forecast (median) position.
geometry_msgs/Point position
# Forecast velocity: the path's central difference (one-sided at the ends).
geometry_msgs/Vector3 velocity
# Calibrated 3x3 position covariance, row-major, m^2; never zero. Its 90 % ellipsoid
# (d^T C^-1 d <= 6.251, the chi-square(3) 0.9 quantile) covers 90 % of the errors observed at this lead.
float64[9] position_covariance
# Radius around `position` holding 50 % / 90 % of the errors observed at this lead, m.
float64 band50_radius
float64 band90_radius
