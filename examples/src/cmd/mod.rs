//! One module per subcommand.

pub(crate) mod ik;
pub(crate) mod maxflow;
pub(crate) mod plan;
pub(crate) mod segment;
pub(crate) mod threshold;
