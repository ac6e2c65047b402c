# obstacle_forecaster: every parameter with its default (docs/parameters.md has the full table).
# `obstacle_forecaster run --check` prints the current defaults; scripts/refresh_default_yaml.py
# rewrites the values below from it.
# Use:  obstacle_forecaster run --params-file config/default.yaml
# The node key also matches `/**:` (any node) or `/ns/obstacle_forecaster` (a namespaced node).
obstacle_forecaster:
  ros__parameters:
    # --- inputs -----------------------------------------------------------------------------
    obstacle_topics: ['/uav/pose']   # pose topics, one per obstacle (required unless obstacle_topic_pattern is set)
    obstacle_ids: []                 # empty: topic without trailing /pose  (/uav/pose -> uav)
    obstacle_types: []               # empty: all geometry_msgs/msg/PoseStamped; or one per topic / one for all:
                                     # PoseStamped, PoseWithCovarianceStamped, Odometry, PointStamped
    obstacle_topic_pattern: ''       # e.g. '/*/pose': also track every matching pose topic of the graph
                                     # (* = any characters in one segment, ** = any segments)
    obstacle_forget_after: 10.0      # s without a publisher before a pattern-matched topic is freed
    shard_count: 1                   # instances sharing the obstacles (by a stable hash of the id)
    shard_index: 0                   # this instance's index, 0 .. shard_count - 1
    input_reliability: 'best_effort' # best_effort matches reliable and best-effort publishers
    input_depth: 10                  # KeepLast depth of the input subscriptions, messages
    max_sample_rate: 200.0           # Hz; faster samples are skipped (bounds buffer and fit cost)
    # --- forecasts (run time) -------------------------------------------------------------------
    prediction_period: 0.1           # s between refits of one obstacle
    horizon: 2.0                     # s ahead
    time_step: 0.1                   # s between forecast poses (horizon / time_step <= 200)
    stale_timeout: 1.0               # s without an accepted sample -> one `stale` forecast, then silence
    path_frame_override: ''          # non-empty: frame_id written on outputs (no transform applied)
    obstacle_radius: 0.5             # m, body radius of every obstacle (ObstacleForecast.radius) ...
    obstacle_radii: []               # ... but these: ['id=radius', ...], e.g. ['uav1=0.3', 'ped=0.25']
    # --- outputs ------------------------------------------------------------------------------
    output_depth: 5                  # KeepLast depth of the reliable, volatile output publishers
    publish_markers: true
    markers_topic: '~/markers'       # ~ = the node's private namespace -> /obstacle_forecaster/markers
    marker_lifetime: 0.5             # s (0: forever)
    max_position: 1000000.0          # m: a sample with a coordinate beyond +-this is dropped
    max_future: 1.0                  # s: a sample stamped further ahead of the node's clock is dropped
    name_check_wait: 4.0             # s: at start, refuse to run when a node of this name is in the graph (0: no check)
    publish_diagnostics: true
    diagnostics_topic: '/diagnostics'
    diagnostics_period: 1.0          # s
    # --- engine: history and window -----------------------------------------------------------
    window_mode: 'ladder'            # ladder: window length chosen by the data at every refit; elastic: thesis Algorithm 2
    window_min_s: 0.5                # s, shortest fitting window (the ladder's first rung)
    window_max_s: 8.0                # s, longest fitting window
    window_ladder_ratio: 1.5         # ratio between consecutive rungs of the ladder
    score_memory_s: 0.5              # s, short forgetting time constant of the ladder's per-sample scores (the long one: 8x)
    window_grow: 1.5                 # elastic: factor when the last scored forecast's RMSE fell
    window_shrink: 0.75              # elastic: factor when it rose
    gap_s: 1.0                       # s; a longer step between samples restarts the history
    max_samples: 4096                # samples held per obstacle (memory bound)
    score_horizon_s: 1.0             # s of lead over which the engine scores its own forecasts
    # --- engine: library and weak form --------------------------------------------------------
    coupling: 'axis'                 # axis (each axis its own equation) or full
    poly_degree: 1                   # degree of the position monomials (1..3)
    test_fn_exponent: 3              # q of the test functions (1 - ((t - c)/h)^2)^q, 3..12
    support_frac: 0.45                # test-function support as a fraction of the window
    support_min_steps: 4.0           # smallest support, in median sample steps
    test_functions_max: 32           # most test functions per window
    min_samples: 12                  # fewest samples before the weak fit is tried (window floor)
    # --- engine: sparse regression and selection -------------------------------------------------
    optimizer: 'sr3_l0'              # sr3_l0, sr3_l1 or stlsq
    nu_grid: [0.03333333333333333, 0.1, 0.3333333333333333, 1.0, 3.3333333333333335]
    tau_min: 0.0
    tau_max: 0.2
    tau_grid_len: 11
    holdout_frac: 0.25               # latest fraction of test functions held out for AICc
    selection_score: 'simulation'    # how AICc's residual is measured on the held-out part
    selection_fit_window: true       # fit the grid on the whole window (false: only before the held-out split)
    signal_gate: 2.0                 # noise gate of the acceleration equations (0 = off)
    max_iter: 100
    # --- engine: ensemble, guards, fallbacks ---------------------------------------------------
    ensemble_members: 20             # bootstrap members (1 = no ensemble)
    seed: 0
    ic_weight_tau_s: 1.2             # s, time constant of the initial-state fit weights
    max_growth_rate_per_s: 1.0       # 1/s, largest admitted growth rate of the identified model
    max_speed_mps: 100.0             # m/s along a forecast before it counts as diverged
    max_accel_mps2: 50.0             # m/s^2 along a forecast before it counts as diverged
    outlier_gate: 6.0                # noise scales a sample may jump off its neighbours' line before it is left out (0 = off)
    fallback_fit_s: 0.325            # s of recent samples fitted by the CV / CA fallbacks
    choice: 'blend'            # best_recent (model / CV / CA by recent error) or model_only
    choice_forget: 0.95               # forgetting factor of the recent-error scores (0..1)
    band_history: 60                 # scored errors kept per lead step for calibrated bands
    band_adapt: 0.02                 # step of the adaptive 90 % band scale (0 = off)
    refine: true                     # output-error refinement of the median model's coefficients
    refine_weight_tau_s: 0.0         # s, time constant of the refinement weights (0 = uniform)
    selection_per_axis: true         # one (tau, nu) per axis, each by its own AICc
    enumerate_supports: false        # also offer AICc every support of [1, x, vx] (per axis)
    band_normalized: true            # calibrate bands on errors / the candidates' disagreement
    # --- engine: keys added since the list above was written ---------------------------------
    hindcast_prior: true             # before the first scored forecast, choose by hindcast on the window tail
    choice_still: true               # also offer the choice a held position (the CV fit's, smoothed)
    partial_score_min_s: 0.2         # s of truth a pending forecast needs before the choice uses its error (0 = off)
    gravity_mps2: 9.81               # m/s^2 along -z (z up); a CA span consistent with free fall is fitted with it (0 = off)
