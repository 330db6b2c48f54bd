//! GPU structs (to be written).
