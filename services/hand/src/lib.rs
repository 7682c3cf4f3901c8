//! handsync-hand (work in progress)
