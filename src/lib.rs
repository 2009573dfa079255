//! Visage: the desktop app over `visage-render` and `visage-face` (the command line lives in the binary).

pub mod app;
