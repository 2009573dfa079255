//! A seeded, deterministic fuzz of every reader of user files: the project's own OBJ
//! (with its MTL and a texture), glTF (data URI, and external buffer and image), GLB,
//! session, label and landmark files, mutated by bit flips, chunk deletion and duplication,
//! number tokens replaced by extremes, and truncation. Every case must end in `Ok` or a
//! typed error, never a panic.
//!
//! The default run does a few thousand cases in seconds; `VISAGE_FUZZ_CASES=1000000
//! cargo test --release fuzz` runs a long one.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::Path;
use std::sync::Arc;

use glam::Vec2;
use visage_core::mesh::export::{glb_bytes, gltf_text, obj_text};
use visage_core::mesh::shapes;
use visage_core::regions::{
    LabelFile, Landmarks, MeshContext, default_face_regions, segment, symmetry_plane,
};
use visage_core::sculpt::Sculpt;
use visage_core::session::Session;
use visage_core::{Camera, Mesh, Shading, ShadingMode};

/// Cases per file kind: `VISAGE_FUZZ_CASES` overrides the default.
fn cases(default: usize) -> usize {
    std::env::var("VISAGE_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// SplitMix64: a seeded generator, so every run mutates the same way (a few lines,
/// where proptest's generator only exposes the newer `rand` traits).
struct TestRng(u64);

impl TestRng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
}

/// Values that break parsers: not-a-number, infinities, huge, negative, past `u32`.
const EXTREMES: [&str; 8] = [
    "NaN",
    "inf",
    "-inf",
    "1e308",
    "-1",
    "4294967296",
    "0",
    "99999999999999999999",
];

/// One mutation of `seed`, chosen by `rng`.
fn mutate(seed: &[u8], rng: &mut TestRng) -> Vec<u8> {
    let mut out = seed.to_vec();
    let n = |rng: &mut TestRng, k: usize| (rng.next_u64() % k.max(1) as u64) as usize;
    for _ in 0..1 + n(rng, 3) {
        let len = out.len();
        match n(rng, 5) {
            0 if len > 0 => {
                // Bit flips.
                for _ in 0..1 + n(rng, 8) {
                    let at = n(rng, len);
                    out[at] ^= 1 << n(rng, 8);
                }
            }
            1 if len > 0 => {
                // Delete a chunk.
                let at = n(rng, len);
                let end = (at + 1 + n(rng, 64)).min(len);
                out.drain(at..end);
            }
            2 if len > 0 => {
                // Duplicate a chunk in place.
                let at = n(rng, len);
                let end = (at + 1 + n(rng, 64)).min(len);
                let chunk = out[at..end].to_vec();
                let to = n(rng, len);
                out.splice(to..to, chunk);
            }
            3 => {
                // Replace a number token with an extreme value.
                let starts: Vec<usize> = (0..len)
                    .filter(|&i| {
                        out[i].is_ascii_digit() && (i == 0 || !out[i - 1].is_ascii_alphanumeric())
                    })
                    .collect();
                if !starts.is_empty() {
                    let at = starts[n(rng, starts.len())];
                    let end = (at..len)
                        .find(|&i| !(out[i].is_ascii_digit() || b".eE+-".contains(&out[i])))
                        .unwrap_or(len);
                    let value = EXTREMES[n(rng, EXTREMES.len())].as_bytes().to_vec();
                    out.splice(at..end, value);
                }
            }
            _ => out.truncate(n(rng, len + 1)),
        }
    }
    out
}

/// Runs `read` on `count` mutations of each of `seeds` (file name, bytes) written into
/// one folder, one file mutated per case; fails on the first panic, naming the case.
fn fuzz(kind: &str, seeds: &[(&str, Vec<u8>)], count: usize, read: impl Fn(&Path) -> bool) {
    let dir = tempfile::tempdir().expect("temp dir");
    let write_all = || {
        for (name, bytes) in seeds {
            std::fs::write(dir.path().join(name), bytes).expect("write seed");
        }
    };
    write_all();
    let main = dir.path().join(seeds[0].0);
    assert!(read(&main), "{kind}: the unmutated seed must read");
    let mut rng = TestRng(
        kind.bytes()
            .fold(0, |h: u64, b| h.wrapping_mul(31) + u64::from(b)),
    );
    let (mut ok, mut refused) = (0, 0);
    for case in 0..count {
        let (name, seed) = &seeds[case % seeds.len()];
        let mutated = mutate(seed, &mut rng);
        std::fs::write(dir.path().join(name), &mutated).expect("write case");
        match catch_unwind(AssertUnwindSafe(|| read(&main))) {
            Ok(true) => ok += 1,
            Ok(false) => refused += 1,
            Err(_) => {
                let kept = std::env::temp_dir().join(format!("visage-fuzz-{kind}-{case}-{name}"));
                let _ = std::fs::write(&kept, &mutated);
                panic!(
                    "{kind} case {case} ({name}) panicked; the input is in {}",
                    kept.display()
                );
            }
        }
        std::fs::write(dir.path().join(name), seed).expect("restore seed");
    }
    eprintln!("{kind}: {count} cases, {ok} read, {refused} refused with an error");
}

/// A small mesh with texture coordinates on every corner.
fn small_mesh() -> Mesh {
    let mut mesh = shapes::fan(10.0, 6);
    mesh.corner_uvs = Some(
        (0..mesh.triangle_count())
            .map(|t| {
                [
                    Vec2::new(0.1, 0.2),
                    Vec2::new(0.5, t as f32 / 8.0),
                    Vec2::new(0.9, 0.7),
                ]
            })
            .collect::<Vec<_>>()
            .into(),
    );
    mesh
}

/// A 4×4 PNG.
fn png() -> Vec<u8> {
    let img = image::RgbImage::from_fn(4, 4, |x, y| image::Rgb([x as u8 * 60, y as u8 * 60, 128]));
    let mut bytes = std::io::Cursor::new(Vec::new());
    img.write_to(&mut bytes, image::ImageFormat::Png)
        .expect("png");
    bytes.into_inner()
}

fn loads(path: &Path) -> bool {
    Mesh::load(path).is_ok()
}

#[test]
fn fuzz_obj_with_its_mtl_and_texture() {
    let obj = format!("mtllib m.mtl\nusemtl skin\n{}", obj_text(&small_mesh()));
    let mtl = b"newmtl skin\nKd 0.8 0.6 0.5\nKs 0.2 0.2 0.2\nmap_Kd t.png\n".to_vec();
    let seeds = [
        ("m.obj", obj.into_bytes()),
        ("m.mtl", mtl),
        ("t.png", png()),
    ];
    fuzz("obj", &seeds, cases(900), loads);
}

#[test]
fn fuzz_gltf_with_a_data_uri_and_glb() {
    let mesh = small_mesh();
    fuzz(
        "gltf",
        &[("m.gltf", gltf_text(&mesh).into_bytes())],
        cases(500),
        loads,
    );
    fuzz("glb", &[("m.glb", glb_bytes(&mesh))], cases(500), loads);
}

#[test]
fn fuzz_gltf_with_an_external_buffer_and_image() {
    // The data URI moved into m.bin, and a texture in t.png.
    let mesh = small_mesh();
    let mut doc: serde_json::Value = serde_json::from_str(&gltf_text(&mesh)).expect("json");
    let uri = doc["buffers"][0]["uri"]
        .as_str()
        .expect("a data URI")
        .to_string();
    let data = uri.split_once("base64,").expect("base64").1;
    use base64::Engine as _;
    let bin = base64::engine::general_purpose::STANDARD
        .decode(data)
        .expect("base64");
    doc["buffers"][0]["uri"] = serde_json::json!("m.bin");
    doc["images"] = serde_json::json!([{"uri": "t.png"}]);
    doc["textures"] = serde_json::json!([{"source": 0}]);
    doc["materials"] =
        serde_json::json!([{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}]);
    doc["meshes"][0]["primitives"][0]["material"] = serde_json::json!(0);
    let seeds = [
        ("m.gltf", doc.to_string().into_bytes()),
        ("m.bin", bin),
        ("t.png", png()),
    ];
    fuzz("gltf-external", &seeds, cases(600), loads);
}

#[test]
fn fuzz_session_and_label_files() {
    let mesh = Arc::new(visage_core::mesh::default_face::default_face());
    let context = MeshContext::new(Arc::clone(&mesh));
    let (labels, landmarks) = default_face_regions(&mesh).expect("committed labels");
    let plane = symmetry_plane(&context, &labels);
    let sculpt = Sculpt::new(context, labels, landmarks, plane);
    let session = Session::capture(
        &sculpt,
        None,
        Camera::framing(glam::Vec3::ZERO, 150.0),
        &Shading::new(ShadingMode::Cubic),
    );
    fuzz(
        "session",
        &[("s.visage.json", session.to_json().into_bytes())],
        cases(500),
        |p| Session::load(p).is_ok_and(|s| s.restore(p, Arc::clone(&mesh)).is_ok()),
    );
    let labels = LabelFile::new(&mesh, sculpt.labels(), &sculpt.landmarks);
    fuzz(
        "labels",
        &[("l.regions.json", labels.to_json().into_bytes())],
        cases(500),
        |p| LabelFile::load(p, &mesh).is_ok(),
    );
}

#[test]
fn fuzz_landmark_files() {
    // As `visage regions --landmarks` reads them (`Landmarks::from_json`), then the
    // segmentation they drive.
    let mesh = Arc::new(visage_core::mesh::default_face::default_face());
    let context = MeshContext::new(Arc::clone(&mesh));
    let (_, landmarks) = default_face_regions(&mesh).expect("committed labels");
    let text = serde_json::to_string_pretty(&landmarks).expect("json");
    fuzz(
        "landmarks",
        &[("l.json", text.into_bytes())],
        cases(500),
        |p| {
            std::fs::read_to_string(p).is_ok_and(|text| {
                Landmarks::from_json(&text).is_ok_and(|l| segment(&context, Some(&l)).is_ok())
            })
        },
    );
}
