//! GPU bitonic sort (to be written).
