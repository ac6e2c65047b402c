# Every obstacle's newest forecast after a refit round, in one message, published on ~/forecasts for
# planners that want a single subscription. Each forecast keeps its own header (stamp and frame).

# stamp: the node's clock when the round ended; frame_id: empty unless every forecast shares a frame.
std_msgs/Header header
ObstacleForecast[] forecasts
