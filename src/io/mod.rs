//! Readers and writers of point-cloud files.

pub mod atomic;
