//! Homogeneous stress–stretch curves (placeholder, filled below).
