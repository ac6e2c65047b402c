//! Baselines with the [`super::Predictor`] interface: hold, constant-velocity and
//! constant-acceleration Kalman filters (being written).
