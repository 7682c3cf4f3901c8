//! handsync-tactile (work in progress)
