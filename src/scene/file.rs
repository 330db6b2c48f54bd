//! The JSON scene file (to be written).
