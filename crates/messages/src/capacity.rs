//! The fixed capacities of the messages: every array in a message has one of
//! these lengths, so a message never points to the heap and its layout is the
//! same in every process and every language binding.

/// Maximum number of joints in a message (= `horizon_arm::MAX_LINKS`).
pub const MAX_JOINTS: usize = 8;
/// Maximum number of obstacles in an [`ObstacleSet`](crate::ObstacleSet).
pub const MAX_OBSTACLES: usize = 16;
/// Maximum number of nodes in a [`Horizon`](crate::Horizon).
pub const MAX_NODES: usize = 128;
/// Capacity of one node's feedback gain matrix in a [`Horizon`](crate::Horizon):
/// an n × 2n matrix for n ≤ [`MAX_JOINTS`] (row-major, the first n·2n entries used).
pub const MAX_GAINS: usize = 2 * MAX_JOINTS * MAX_JOINTS;
