//! # deform-mpm: the Material Point Method (MLS-MPM / APIC, PIC/FLIP). Work in progress.
