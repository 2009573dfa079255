//! A save killed mid-write leaves the previous session file intact and readable: a real
//! child process saves over it again and again, and is killed while a write is under
//! way.

use std::io::Write;
use std::path::Path;
use std::process::Command;
use std::sync::Arc;
use std::time::{Duration, Instant};

use visage_face::regions::{MeshContext, default_face_regions, symmetry_plane};
use visage_face::sculpt::Sculpt;
use visage_face::session::{Session, save_atomically};
use visage_render::shading::ShadingParams;
use visage_render::{Camera, ShadingMode};

const CHILD_ENV: &str = "VISAGE_SAVE_CRASH_CHILD";

fn session(mode: ShadingMode) -> Session {
    let mesh = Arc::new(visage_mesh::default_face::default_face());
    let context = MeshContext::new(Arc::clone(&mesh));
    let (labels, landmarks) = default_face_regions(&mesh).expect("committed labels");
    let plane = symmetry_plane(&context, &labels);
    let sculpt = Sculpt::new(context, labels, landmarks, plane);
    Session::capture(
        &sculpt,
        None,
        Camera::framing(glam::Vec3::ZERO, 150.0),
        &ShadingParams::new(mode),
    )
}

/// The child: saves a session (after 4 MB of whitespace, written slowly, so a write is
/// nearly always under way) over the file named by the environment, until killed.
#[test]
#[ignore = "run by killing_a_save_midway_keeps_the_previous_file as its child process"]
fn child_saving_until_killed() {
    let Some(path) = std::env::var_os(CHILD_ENV) else {
        return;
    };
    let text = session(ShadingMode::Linear).to_json();
    loop {
        let _ = save_atomically(Path::new(&path), |out: &mut dyn Write| {
            // Leading whitespace first, so a torn write is never a readable session.
            for _ in 0..4096 {
                out.write_all(&[b' '; 1024])?;
                out.flush()?;
                std::thread::sleep(Duration::from_micros(200));
            }
            out.write_all(text.as_bytes())
        });
    }
}

#[test]
fn killing_a_save_midway_keeps_the_previous_file() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("face.visage.json");
    let before = session(ShadingMode::Cubic);
    before.save(&path).expect("first save");
    let saving = dir.path().join(".face.visage.json.saving");

    let mut child = Command::new(std::env::current_exe().expect("the test binary"))
        .args([
            "--ignored",
            "--exact",
            "child_saving_until_killed",
            "--nocapture",
        ])
        .env(CHILD_ENV, &path)
        .spawn()
        .expect("a child process");
    // Kill it while a write is half done (in its temporary file, or in the session
    // file itself were saving not atomic).
    let first_len = std::fs::metadata(&path).map_or(0, |m| m.len());
    let deadline = Instant::now() + Duration::from_secs(60);
    loop {
        let len = |p: &Path| std::fs::metadata(p).map_or(0, |m| m.len());
        if len(&saving) > 512 * 1024 || len(&path) > first_len + 512 * 1024 {
            break;
        }
        assert!(Instant::now() < deadline, "the child never started writing");
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().expect("kill");
    child.wait().expect("reaped");

    let after = Session::load(&path).expect("the session file is intact and readable");
    // The previous save, or a complete later one; never a torn file.
    let later = session(ShadingMode::Linear);
    assert!(
        after.to_json() == before.to_json() || after.to_json() == later.to_json(),
        "the file holds a complete session"
    );
    assert!(
        std::fs::metadata(&saving).is_ok_and(|m| m.len() > 0),
        "the kill came while a write was under way"
    );
}
