//! The per-obstacle pipeline shared by the live node and bag replay (being written).
