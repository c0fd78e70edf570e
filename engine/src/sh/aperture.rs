//! The visibility aperture from SH bands 0–1 (to be written).
