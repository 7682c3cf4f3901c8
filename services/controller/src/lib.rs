//! handsync-controller (work in progress)
