//! One module per subcommand.

pub(crate) mod demo;
pub(crate) mod ik;
pub(crate) mod locate;
pub(crate) mod maxflow;
pub(crate) mod plan;
pub(crate) mod segment;
pub(crate) mod threshold;
