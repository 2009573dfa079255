//! The clinical report: a PDF a clinician can hand over, with the face before and after
//! the edit (front, profile, three-quarter), the displacement and asymmetry maps, the
//! measurements against their normal bands, the volume change per region, the mesh's
//! name and fingerprint, the date and the note that this is a simulation.
//!
//! Gathering the report's contents ([`gather`], pictures and tables, testable alone) is
//! kept apart from laying them out on pages ([`layout`]).

mod data;
mod date;
mod pdf;

pub use data::{ReportData, ReportSource, SIMULATION_NOTE, ViewPair, gather, procedure_lines};
pub use date::{civil_from_days, today_utc};
pub use pdf::{PAGE_COUNT, layout};

use visage_face::regions::SegmentError;

/// The report's pictures, pixels square: sharp at the printed size (about 190 dpi),
/// and a report in a few seconds.
pub const REPORT_PICTURE_PX: u32 = 480;

/// Why a report cannot be made.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// The anthropometric landmarks could not be located on the face.
    #[error("cannot locate the landmarks on {mesh}: {source}")]
    Landmarks {
        /// The mesh's name.
        mesh: String,
        /// The cause.
        source: SegmentError,
    },
    /// The PDF could not be written (the PDF library refused the document).
    #[error("cannot write the PDF: {0}")]
    Pdf(String),
}

/// The report of `source` as PDF bytes, its pictures `picture_px` pixels square.
pub fn report_pdf(source: &ReportSource, picture_px: u32) -> Result<Vec<u8>, ReportError> {
    layout(&gather(source, picture_px)?)
}
