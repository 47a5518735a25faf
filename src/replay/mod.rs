//! The 3-D replay of runs in the browser: cable frames recorded at a modest, bounded rate
//! ([`frames`]) and the self-contained `replay.html` that draws them ([`page`]).

pub mod frames;
pub mod page;

pub use frames::ReplayFrames;
pub use page::{replay_html, write_replay, ReplayRun};
