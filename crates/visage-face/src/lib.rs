//! Visage's understanding and editing of a face: the seven regions and the landmarks
//! (`regions`), the template correspondence (`correspondence`), anthropometric
//! measurements against norms (`anthropometry`), scan-to-scan registration and
//! comparison, scan clean-up (`cleanup`), the non-destructive sculpt and its history, the editor that turns the
//! tools' intents into its edits (`editor`), and saved sessions. Built on `visage-mesh`
//! and `visage-render`, which know nothing of it.

pub mod anthropometry;
pub mod cleanup;
pub mod correspondence;
pub mod editor;
pub mod regions;
pub mod registration;
pub mod scan_compare;
pub mod sculpt;
pub mod session;
