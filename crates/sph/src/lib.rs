//! # deform-sph: total-Lagrangian meshless SPH for solids. Work in progress.
