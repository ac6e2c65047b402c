# A quadrotor tracked by motion capture at 50 Hz (e.g. `simulate --scenario uav_takeoff_circle`).
# Keys not given keep their defaults (config/default.yaml).
obstacle_forecaster:
  ros__parameters:
    obstacle_topics: ['/uav/pose']
    obstacle_types: ['PoseStamped']
    input_reliability: 'best_effort'
    max_sample_rate: 100.0           # 2x the sensor rate: jitter passes, bursts are thinned
    prediction_period: 0.1           # 10 Hz refits
    horizon: 2.0
    time_step: 0.1
    stale_timeout: 0.5               # 25 missed samples
    gap_s: 0.5
    max_speed_mps: 20.0              # small UAV
    ensemble_members: 20
