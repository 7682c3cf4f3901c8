//! handsync-grasp (work in progress)
