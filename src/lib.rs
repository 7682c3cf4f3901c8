//! handsync launcher
