//! One module per subcommand.

pub(crate) mod maxflow;
pub(crate) mod threshold;
