# Pedestrians from a people tracker at 2.5 Hz (planar: z = 0), e.g. for a ground robot's MPC.
# Keys not given keep their defaults (config/default.yaml).
/**:
  ros__parameters:
    obstacle_topics: ['/people/p1/pose', '/people/p2/pose', '/people/p3/pose']
    obstacle_ids: ['p1', 'p2', 'p3']
    obstacle_types: ['geometry_msgs/msg/PointStamped']   # one entry: for every topic
    max_sample_rate: 10.0
    prediction_period: 0.4           # one refit per sample
    horizon: 4.0
    time_step: 0.4                   # 10 poses per path
    stale_timeout: 3.0               # 7 missed samples
    window_min_s: 4.0                # >= 10 samples at 2.5 Hz
    window_max_s: 8.0
    gap_s: 2.0                       # tolerate 4 dropped detections
    score_horizon_s: 2.0
    min_samples: 12
    max_speed_mps: 4.0               # running pedestrian
    max_accel_mps2: 3.0
    marker_lifetime: 1.0
