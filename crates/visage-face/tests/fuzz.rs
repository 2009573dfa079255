//! A seeded, deterministic fuzz of every reader of user files: the project's own OBJ
//! (with its MTL and a texture), glTF (data URI, and external buffer and image), GLB,
//! session, label and landmark files, mutated by bit flips, chunk deletion and duplication,
//! number tokens replaced by extremes, and truncation. Every case must end in `Ok` or a
//! typed error, never a panic, and may not allocate much more than reading its unmutated
//! seed does (a length or count taken from the file and allocated before it is checked).
//!
//! The default run does a few thousand cases in seconds; `VISAGE_FUZZ_CASES=1000000
//! cargo test --release fuzz` runs a long one.

use std::alloc::System;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::Path;
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};

use peakmem_alloc::{INSTRUMENTED_SYSTEM, PeakMemAlloc, PeakMemAllocTrait};

use glam::Vec2;
use visage_face::regions::{
    LabelFile, Landmark, Landmarks, MeshContext, default_face_regions, segment, symmetry_plane,
};
use visage_face::sculpt::Sculpt;
use visage_face::session::Session;
use visage_mesh::Mesh;
use visage_mesh::export::{glb_bytes, gltf_text, obj_text, ply_bytes, stl_bytes};
use visage_mesh::shapes;
use visage_render::{Camera, ShadingMode};

/// Counts the bytes each case allocates at its peak.
#[global_allocator]
static ALLOCATOR: &PeakMemAlloc<System> = &INSTRUMENTED_SYSTEM;

/// One test at a time, set-up included, so a case's peak is its own.
static ONE_TEST: Mutex<()> = Mutex::new(());

/// Holds [`ONE_TEST`] for the rest of a test.
fn alone() -> MutexGuard<'static, ()> {
    ONE_TEST.lock().unwrap_or_else(PoisonError::into_inner)
}

/// How much more than its unmutated seed a case may allocate at its peak: a mutation
/// changes at most a few hundred bytes, so a legitimate reader stays close to the seed's
/// peak, while a count from the file allocated unchecked goes far past it.
const PEAK_FACTOR: usize = 4;
/// Slack for allocations that do not scale with the input: buffers, error messages, a
/// decoder's working memory (the PNG decoder takes about 0.5 MB on a corrupt stream,
/// where the 4×4 seed's clean one takes 30 KB).
const PEAK_SLACK_BYTES: usize = 1 << 20;

/// The peak bytes allocated while `f` runs (with [`alone`] held by the test).
fn peak_bytes<T>(f: impl FnOnce() -> T) -> (T, usize) {
    ALLOCATOR.reset_peak_memory();
    let out = f();
    (out, ALLOCATOR.get_peak_memory())
}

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
/// one folder, one file mutated per case; fails on the first panic, or the first case
/// whose peak allocation passes `PEAK_FACTOR` times the seed's, naming the case.
fn fuzz(kind: &str, seeds: &[(&str, Vec<u8>)], count: usize, read: impl Fn(&Path) -> bool) {
    // In memory where the machine has a tmpfs: on a disk, truncating each case's file
    // (and the discard it issues) costs ten times the parsing.
    let shm = Path::new("/dev/shm");
    let dir = if shm.is_dir() {
        tempfile::tempdir_in(shm)
    } else {
        tempfile::tempdir()
    }
    .expect("temp dir");
    for (name, bytes) in seeds {
        std::fs::write(dir.path().join(name), bytes).expect("write seed");
    }
    let main = dir.path().join(seeds[0].0);
    let (read_ok, seed_peak) = peak_bytes(|| read(&main));
    assert!(read_ok, "{kind}: the unmutated seed must read");
    let bound = PEAK_FACTOR * seed_peak + PEAK_SLACK_BYTES;
    let mut rng = TestRng(
        kind.bytes()
            .fold(0, |h: u64, b| h.wrapping_mul(31) + u64::from(b)),
    );
    let (mut ok, mut refused, mut largest) = (0, 0, 0);
    let started = std::time::Instant::now();
    for case in 0..count {
        if case > 0 && case % 100_000 == 0 {
            eprintln!(
                "{kind}: {case} cases in {:.0} s",
                started.elapsed().as_secs_f64()
            );
        }
        let (name, seed) = &seeds[case % seeds.len()];
        let mutated = mutate(seed, &mut rng);
        std::fs::write(dir.path().join(name), &mutated).expect("write case");
        let (outcome, peak) = peak_bytes(|| catch_unwind(AssertUnwindSafe(|| read(&main))));
        let failure = match outcome {
            Ok(true) => {
                ok += 1;
                None
            }
            Ok(false) => {
                refused += 1;
                None
            }
            Err(_) => Some("panicked".to_string()),
        };
        let failure = failure.or_else(|| {
            (peak > bound).then(|| {
                format!("allocated {peak} bytes at its peak, past its bound of {bound} ({PEAK_FACTOR}× the seed's {seed_peak} + {PEAK_SLACK_BYTES})")
            })
        });
        if let Some(failure) = failure {
            let kept = std::env::temp_dir().join(format!("visage-fuzz-{kind}-{case}-{name}"));
            let _ = std::fs::write(&kept, &mutated);
            panic!(
                "{kind} case {case} ({name}) {failure}; the input is in {}",
                kept.display()
            );
        }
        largest = largest.max(peak);
        std::fs::write(dir.path().join(name), seed).expect("restore seed");
    }
    eprintln!(
        "{kind}: {count} cases in {:.1} s, {ok} read, {refused} refused with an error; peak allocation {largest} bytes at most, against {seed_peak} for the seed",
        started.elapsed().as_secs_f64()
    );
}

#[test]
#[should_panic(expected = "past its bound")]
fn a_reader_that_allocates_from_an_unchecked_count_fails_the_fuzz() {
    let _alone = alone();
    // What the bound is for: a reader that trusts a length from the file.
    let seed = b"count 16\n".to_vec();
    fuzz("hungry", &[("c.txt", seed.clone())], 200, |p| {
        let bytes = std::fs::read(p).unwrap_or_default();
        let count = if bytes == seed { 16 } else { 64 << 20 };
        std::hint::black_box(vec![1u8; count]);
        true
    });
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
    let _alone = alone();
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
    let _alone = alone();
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
fn fuzz_ply_binary_and_ascii() {
    let _alone = alone();
    let mesh = small_mesh();
    fuzz("ply", &[("m.ply", ply_bytes(&mesh))], cases(500), loads);
    let mut ascii = format!(
        "ply\nformat ascii 1.0\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nelement face {}\nproperty list uchar int vertex_indices\nend_header\n",
        mesh.vertex_count(),
        mesh.triangle_count()
    );
    for p in &mesh.positions {
        ascii.push_str(&format!("{} {} {} 200 150 120\n", p.x, p.y, p.z));
    }
    for [a, b, c] in mesh.triangles.iter() {
        ascii.push_str(&format!("3 {a} {b} {c}\n"));
    }
    fuzz(
        "ply-ascii",
        &[("a.ply", ascii.into_bytes())],
        cases(500),
        loads,
    );
}

#[test]
fn fuzz_stl_binary_and_ascii() {
    let _alone = alone();
    let mesh = small_mesh();
    fuzz("stl", &[("m.stl", stl_bytes(&mesh))], cases(500), loads);
    let mut ascii = String::from("solid fan\n");
    for tri in mesh.triangles.iter() {
        ascii.push_str("facet normal 0 0 1\nouter loop\n");
        for &v in tri {
            let p = mesh.positions[v as usize];
            ascii.push_str(&format!("vertex {} {} {}\n", p.x, p.y, p.z));
        }
        ascii.push_str("endloop\nendfacet\n");
    }
    ascii.push_str("endsolid fan\n");
    fuzz(
        "stl-ascii",
        &[("a.stl", ascii.into_bytes())],
        cases(500),
        loads,
    );
}

#[test]
fn fuzz_gltf_with_an_external_buffer_and_image() {
    let _alone = alone();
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
    let _alone = alone();
    let mesh = Arc::new(visage_mesh::default_face::default_face());
    let context = MeshContext::new(Arc::clone(&mesh));
    let (labels, landmarks) = default_face_regions(&mesh).expect("committed labels");
    let plane = symmetry_plane(&context, &labels);
    let sculpt = Sculpt::new(context, labels, landmarks, plane);
    let session = Session::capture(
        &sculpt,
        None,
        Camera::framing(glam::Vec3::ZERO, 150.0),
        &visage_render::shading::ShadingParams::new(ShadingMode::Cubic),
    );
    fuzz(
        "session",
        &[("s.visage.json", session.to_json().into_bytes())],
        cases(500),
        |p| Session::load(p).is_ok_and(|s| s.restore(p, Arc::clone(&mesh)).is_ok()),
    );
    let labels = LabelFile::new(&mesh, sculpt.labels(), sculpt.landmarks());
    fuzz(
        "labels",
        &[("l.regions.json", labels.to_json().into_bytes())],
        cases(500),
        |p| LabelFile::load(p, &mesh).is_ok(),
    );
}

#[test]
fn fuzz_landmark_files() {
    let _alone = alone();
    // As `visage regions --landmarks` reads them (`Landmarks::from_json`), then the
    // segmentation they drive.
    let mesh = Arc::new(visage_mesh::default_face::default_face());
    let context = MeshContext::new(Arc::clone(&mesh));
    let (_, mut landmarks) = default_face_regions(&mesh).expect("committed labels");
    // The nose tip moved 2 mm forward: the seed re-fits the template through it, as
    // most mutations do, so its memory is what theirs is measured against.
    if let Some(mut tip) = landmarks.get(Landmark::NoseTip) {
        tip.z += 2.0 / mesh.unit_mm;
        landmarks.insert(Landmark::NoseTip, tip);
    }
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
