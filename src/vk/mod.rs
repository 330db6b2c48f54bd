//! Thin ash layer (to be written).
