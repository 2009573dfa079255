//! Clinical anthropometry: Farkas's named landmarks located on a face mesh, and their
//! files (CSV, 3D Slicer `.fcsv`, MeshLab `.pp`) and pictures.

mod files;
mod landmarks;
mod picture;

pub use files::{LandmarkFormat, LandmarkIoError, read_landmarks, write_landmarks};
pub use landmarks::{AnthroLandmarks, LandmarkId, Located, Point, Side, Status, locate};
pub use picture::landmark_picture;
