//! Bag in → the node's per-obstacle pipeline → bag out (being written).
