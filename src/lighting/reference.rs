//! The float64 reference evaluation of `LIGHTING.md` (to be written).
