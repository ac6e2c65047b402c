//! The ROS 2 node: parameters and command line, discovery, and the async node on ros2-client.
//!
//! [`params`], [`params_file`], [`ros_args`] and [`names`] turn the command line and parameter
//! files into validated settings; [`discovery`] builds the DDS participant from the ROS_*
//! environment; the node itself feeds each obstacle's samples through [`crate::pipeline`].
//! [`topics`] and [`graph_watch`] find obstacles in the graph (`obstacle_topic_pattern`);
//! [`shard`] splits them between instances.

pub mod clock;
pub mod diag;
pub mod discovery;
pub mod engine_params;
pub mod graph_watch;
pub mod identify_pool;
pub mod name_check;
pub mod names;
pub mod outputs;
pub mod params;
pub mod params_file;
pub mod radii;
pub mod ros_args;
pub mod rosout;
pub mod runner;
pub mod schedule;
pub mod settings;
pub mod shard;
pub mod topics;
pub mod warn_limit;
