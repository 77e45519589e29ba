//! The kinds of failure a caller (or a test) can tell apart without reading
//! the message: bad input, a budget exceeded, an untrustworthy cache file,
//! and — from the engine — an unstable simulation
//! (`crate::engine::Instability`). Errors travel as `anyhow::Error` with
//! context added on the way up; [`kind`] finds the typed one in the chain.

/// A typed failure; the message names the file, key or value.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A pipeline file, a `--set` or a parameter value that cannot run.
    #[error("{0}")]
    BadInput(String),
    /// The run would exceed a particle, memory or step limit.
    #[error("{0}")]
    OverBudget(String),
    /// A cached or given file that is corrupt, misnamed or not a checkpoint.
    #[error("{0}")]
    Cache(String),
    /// A stage stopped at a safe point with an in-stage snapshot (its
    /// wall time was up, `--stop-after`); the same command continues it.
    #[error("{0}")]
    Paused(String),
}

/// What went wrong, as a kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    BadInput,
    OverBudget,
    Cache,
    Unstable,
    Paused,
}

impl Kind {
    /// The CLI's exit code for this kind (documented in `clathrate --help`):
    /// 2 bad input (as clap's usage errors), 3 over budget, 4 cache
    /// trouble, 5 unstable simulation, 7 paused with an in-stage snapshot
    /// (`--stop-after`). 0 is success, 1 "different" (`diff`) or "not all
    /// cached" (`status`), [`EXIT_OTHER`] any other failure.
    pub fn exit_code(self) -> u8 {
        match self {
            Kind::BadInput => 2,
            Kind::OverBudget => 3,
            Kind::Cache => 4,
            Kind::Unstable => 5,
            Kind::Paused => 7,
        }
    }
}

/// Exit code of a failure of no typed kind (I/O, a failed figure, …).
pub const EXIT_OTHER: u8 = 6;

/// The exit code for `e`: its kind's, or [`EXIT_OTHER`].
pub fn exit_code(e: &anyhow::Error) -> u8 {
    kind(e).map_or(EXIT_OTHER, Kind::exit_code)
}

/// A [`Error::BadInput`] with this message.
pub fn bad_input(msg: impl Into<String>) -> anyhow::Error {
    Error::BadInput(msg.into()).into()
}

/// The kind of the first typed error in `e`'s chain, if any.
pub fn kind(e: &anyhow::Error) -> Option<Kind> {
    e.chain().find_map(|c| {
        if let Some(t) = c.downcast_ref::<Error>() {
            return Some(match t {
                Error::BadInput(_) => Kind::BadInput,
                Error::OverBudget(_) => Kind::OverBudget,
                Error::Cache(_) => Kind::Cache,
                Error::Paused(_) => Kind::Paused,
            });
        }
        c.downcast_ref::<crate::engine::Instability>()
            .map(|_| Kind::Unstable)
    })
}
