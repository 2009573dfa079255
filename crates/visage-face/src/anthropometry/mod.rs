//! Clinical anthropometry: Farkas's named landmarks located on a face mesh, their
//! files (CSV, 3D Slicer `.fcsv`, MeshLab `.pp`) and pictures, and the standard
//! measurements with their normal bands, before and after an edit; and the face's
//! asymmetry against its registered mirror image and between paired landmarks.

mod asymmetry;
mod files;
mod landmarks;
mod measurements;
mod paired;
mod picture;
mod placed;

pub use asymmetry::{Asymmetry, RegionAsymmetry, asymmetry};
pub use files::{LandmarkFormat, LandmarkIoError, read_landmarks, write_landmarks};
pub use landmarks::{AnthroLandmarks, LandmarkId, Located, Point, Side, Status, locate};
pub use measurements::{
    BAND_SOURCES, Change, Measure, Quantity, Value, compare_measurements, measurements,
};
pub use paired::{PairedDifference, paired_differences};
pub use picture::frame_face;
pub use picture::{landmark_picture, profile_measures_picture};
pub use placed::{PlacedLandmark, Placements};
