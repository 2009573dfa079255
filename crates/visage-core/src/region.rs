//! The seven facial regions of `design.md`, numbered so the paper's degree rule holds.

/// Names of region ids 0–7.
pub const REGION_NAMES: [&str; 8] = [
    "outside",
    "nose",
    "forehead",
    "eyes and brows",
    "cheeks",
    "lips",
    "chin",
    "jaw and temples",
];

/// The name of a region id (`"unknown"` beyond 7).
pub fn region_name(id: u8) -> &'static str {
    REGION_NAMES.get(id as usize).copied().unwrap_or("unknown")
}
