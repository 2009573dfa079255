//! What the app's test files share.

use egui_kittest::Harness;
use visage::app::VisageApp;

/// Steps the app until its background work (loading, rendering, exports) is done and a
/// full run of frames (the panels catching up) stays idle.
pub fn settle(h: &mut Harness<'_, VisageApp>) {
    let start = std::time::Instant::now();
    loop {
        // `step`, not `run`: the status bar's spinner repaints while work is running.
        h.step();
        if !h.state().is_busy() && h.try_run().is_ok() && !h.state().is_busy() {
            return;
        }
        assert!(
            start.elapsed() < std::time::Duration::from_secs(120),
            "the app is still busy after 120 s"
        );
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
}
