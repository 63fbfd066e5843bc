//! Shared helpers of the end-to-end tests (see the `tests/` folder of this crate).
