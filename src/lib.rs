//! Visage: the desktop app over `visage-core` (the command line lives in the binary).

pub mod app;
