//! Phase function and particle shading math (to be written).
