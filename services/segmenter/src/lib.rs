//! handsync-segmenter (work in progress)
