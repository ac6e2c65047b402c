# Parameters of the live interop test (tests/node_interop.rs).
obstacle_forecaster:
  ros__parameters:
    obstacle_topics: ['/uav/pose', '/uav2/pose']
    prediction_period: 0.1
    horizon: 2.0
    time_step: 0.1
    stale_timeout: 1.0
