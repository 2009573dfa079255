//! Mesh loading: every shared asset with its documented counts, a glTF round trip, and
//! hostile or broken files.

use std::path::{Path, PathBuf};

use base64::Engine as _;

use glam::Vec3;
use visage_mesh::color::srgb_to_linear;
use visage_mesh::default_face::default_face;
use visage_mesh::export::{glb_bytes, gltf_text};
use visage_mesh::{Mesh, MeshError};
use visage_mesh::{MeshErrorKind, shapes};

fn shared_assets() -> Option<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/assets");
    if dir.is_dir() {
        Some(dir)
    } else {
        eprintln!(
            "SKIPPED: {} is absent; the shared meshes were not checked",
            dir.display()
        );
        None
    }
}

#[test]
fn shared_meshes_load_with_their_documented_counts() {
    let Some(assets) = shared_assets() else {
        return;
    };
    // (file, vertices, triangles) from ../shared/assets/README.md; its MediaPipe row
    // gives 898 triangles for both files, but the iris model adds 8 iris triangles
    // (906 `f` lines in the file itself).
    let expected = [
        ("makehuman/base.obj", 19_158, 36_972),
        ("makehuman/makehuman_head_from_base.obj", 4_244, 8_440),
        ("scans/leeperrysmith/LeePerrySmith.obj", 8_838, 17_672),
        ("scans/ict/ict_face_head_skin.obj", 14_062, 28_068),
        ("mediapipe/canonical_face_model.obj", 468, 898),
        ("mediapipe/face_model_with_iris.obj", 478, 906),
    ];
    for (file, vertices, triangles) in expected {
        let path = assets.join(file);
        if !path.exists() {
            eprintln!("SKIPPED: {} is absent", path.display());
            continue;
        }
        let mesh = Mesh::load(&path).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(
            (
                mesh.vertex_count(),
                mesh.triangle_count(),
                mesh.stats.dropped_degenerate
            ),
            (vertices, triangles, 0),
            "{file}"
        );
    }
    // Units guessed from the head's breadth: MakeHuman is in decimetres, ICT in
    // centimetres; the Lee Perry-Smith bust has no standard unit.
    let unit = |file: &str| {
        Mesh::load(&assets.join(file))
            .map(|m| m.unit_mm)
            .unwrap_or(f32::NAN)
    };
    assert_eq!(unit("makehuman/makehuman_head_from_base.obj"), 100.0);
    assert_eq!(unit("scans/ict/ict_face_head_skin.obj"), 10.0);
    let lps_unit = unit("scans/leeperrysmith/LeePerrySmith.obj");
    assert!((20.0..80.0).contains(&lps_unit), "LPS unit {lps_unit} mm");

    let lps = Mesh::load(&assets.join("scans/leeperrysmith/LeePerrySmith.obj")).expect("LPS loads");
    let maps = &lps.materials[lps.triangle_material[0] as usize];
    assert!(
        maps.albedo.is_some() && maps.specular.is_some(),
        "LPS colour and specular maps"
    );
    assert!(lps.corner_uvs.is_some() && !lps.stats.normals_computed);
}

#[test]
fn default_face_is_embedded_with_its_unit() {
    let face = default_face();
    assert_eq!(face.unit_mm, 100.0);
    assert!(face.vertex_count() > 4000 && face.triangle_count() > 8000);
    assert_eq!(face.stats.dropped_degenerate, 0);
    // Head height about 20–30 cm.
    let (lo, hi) = face.bounds();
    let height_mm = (hi.y - lo.y) * face.unit_mm;
    assert!((200.0..320.0).contains(&height_mm), "{height_mm} mm");
}

#[test]
fn degenerate_triangles_are_dropped_and_counted() {
    let obj = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\ng a\nf 1 2 3\nf 1 2 4\nf 1 1 3\ng b\nf 2 4 3\n";
    let mesh = load_bytes("degenerate.obj", obj).expect("loads");
    assert_eq!(mesh.triangle_count(), 2);
    assert_eq!(mesh.stats.dropped_degenerate, 2);
    // Groups keep their (shifted) ranges.
    let groups: Vec<_> = mesh
        .groups
        .iter()
        .map(|g| (g.name.as_str(), g.first_triangle, g.triangle_count))
        .collect();
    assert_eq!(groups, vec![("a", 0, 1), ("b", 1, 1)]);
    assert!(mesh.stats.normals_computed);
    assert!(mesh.normals.iter().all(|n| (n.length() - 1.0).abs() < 1e-5));
}

#[test]
fn missing_textures_warn_and_outside_textures_fail() {
    let dir = tempfile::tempdir().expect("temp dir");
    let obj = b"mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nusemtl skin\nf 1/1 2/2 3/3\n";
    std::fs::write(dir.path().join("m.obj"), obj).expect("write");
    std::fs::write(dir.path().join("m.mtl"), b"newmtl skin\nmap_Kd gone.png\n").expect("write");
    let mesh = Mesh::load(&dir.path().join("m.obj")).expect("loads despite the missing map");
    assert!(
        mesh.stats.warnings.iter().any(|w| w.contains("gone.png")),
        "{:?}",
        mesh.stats.warnings
    );
    assert!(mesh.materials.iter().all(|m| m.albedo.is_none()));

    std::fs::write(
        dir.path().join("m.mtl"),
        b"newmtl skin\nmap_Kd ../../secret.png\n",
    )
    .expect("write");
    let err = Mesh::load(&dir.path().join("m.obj")).expect_err("refused");
    assert!(matches!(err.kind, MeshErrorKind::OutsideFolder(_)), "{err}");

    // A map wider than the bound is refused from its header: a warning, no texture.
    let wide = image::GrayImage::new(visage_mesh::MAX_TEXTURE_SIDE + 1, 1);
    wide.save(dir.path().join("wide.png")).expect("png");
    std::fs::write(dir.path().join("m.mtl"), b"newmtl skin\nmap_Kd wide.png\n").expect("write");
    let mesh = Mesh::load(&dir.path().join("m.obj")).expect("loads without the map");
    assert!(
        mesh.stats
            .warnings
            .iter()
            .any(|w| w.contains("wide.png") && w.contains("limit")),
        "{:?}",
        mesh.stats.warnings
    );
    assert!(mesh.materials.iter().all(|m| m.albedo.is_none()));
}

#[test]
fn gltf_with_a_data_uri_round_trips() {
    let dir = tempfile::tempdir().expect("temp dir");
    for mesh in [default_face(), shapes::icosphere(2.0, 2)] {
        for (name, bytes) in [
            ("m.gltf", gltf_text(&mesh).into_bytes()),
            ("m.glb", glb_bytes(&mesh)),
        ] {
            let path = dir.path().join(name);
            std::fs::write(&path, bytes).expect("write");
            let back = Mesh::load(&path).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(back.vertex_count(), mesh.vertex_count(), "{name}");
            assert_eq!(back.triangle_count(), mesh.triangle_count(), "{name}");
            for (a, b) in mesh.triangles.iter().zip(back.triangles.iter()) {
                for k in 0..3 {
                    assert_eq!(mesh.positions[a[k] as usize], back.positions[b[k] as usize]);
                    let dn = mesh.normals[a[k] as usize].dot(back.normals[b[k] as usize]);
                    assert!(dn > 0.9999, "{name}: normals differ");
                }
            }
            assert_eq!(back.corner_uvs, mesh.corner_uvs, "{name}: UVs");
        }
    }
}

#[test]
fn exported_meshes_of_every_format_load_back() {
    let dir = tempfile::tempdir().expect("temp dir");
    let face = default_face();
    for name in ["face.obj", "face.gltf", "face.glb", "face.ply", "face.stl"] {
        let path = dir.path().join(name);
        visage_mesh::export::save(&face, &path).expect("export");
        let back = Mesh::load(&path).unwrap_or_else(|e| panic!("{e}"));
        // STL keeps no shared vertices: the weld joins the facets' corners again.
        assert_eq!(
            (back.vertex_count(), back.triangle_count()),
            (face.vertex_count(), face.triangle_count()),
            "{name}"
        );
        let (lo, hi) = back.bounds();
        let (flo, fhi) = face.bounds();
        assert!(
            (lo - flo).length() < 1e-5 && (hi - fhi).length() < 1e-5,
            "{name}"
        );
        let stl = name.ends_with("stl");
        assert_eq!(
            back.corner_uvs.is_some(),
            !stl,
            "{name}: UVs kept but in STL"
        );
        if name.ends_with("ply") || stl {
            assert_eq!(back.positions, face.positions, "{name}");
            assert_eq!(&back.triangles[..], &face.triangles[..], "{name}");
            assert_eq!(back.stats.normals_computed, stl, "{name}");
        }
    }
    let ply = Mesh::load(&dir.path().join("face.ply")).expect("ply");
    assert!(
        ply.normals
            .iter()
            .zip(&face.normals)
            .all(|(a, b)| (*a - *b).length() < 1e-6),
        "the file's normals are kept"
    );
    let (a, b) = (
        ply.corner_uvs.as_deref().expect("uvs"),
        face.corner_uvs.as_deref().expect("uvs"),
    );
    assert!(
        a.iter()
            .flatten()
            .zip(b.iter().flatten())
            .all(|(p, q)| (*p - *q).length() < 1e-6)
    );
    let err =
        visage_mesh::export::save(&face, &dir.path().join("face.xyz")).expect_err("unknown format");
    assert!(err.to_string().contains("face.xyz"));
}

/// A PLY header for `vertices` (x y z and the properties after) and `faces`.
fn ply_header(format: &str, vertices: usize, faces: usize, vertex_extra: &str) -> String {
    format!(
        "ply\nformat {format} 1.0\ncomment a scanner's file\nelement vertex {vertices}\nproperty float x\nproperty float y\nproperty float z\n{vertex_extra}element face {faces}\nproperty list uchar int vertex_indices\nend_header\n"
    )
}

#[test]
fn ply_ascii_with_quads_colours_and_extra_elements() {
    // A unit square as one quad and a triangle fan's pentagon, colours as uchar, an
    // extra property on the vertices and an extra element after the faces.
    let text = "ply\nformat ascii 1.0\nelement vertex 9\nproperty double x\nproperty double y\nproperty double z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nproperty float confidence\nelement face 2\nproperty list uchar uint vertex_indices\nelement camera 1\nproperty float focal\nend_header\n\
        0 0 0 255 0 0 0.5\n1 0 0 0 255 0 0.5\n1 1 0 0 0 255 0.5\n0 1 0 9 9 9 0.5\n\
        3 0 0 0 0 0 1\n4 0 0 0 0 0 1\n4 1 0 0 0 0 1\n3.5 2 0 0 0 0 1\n3 1 0 0 0 0 1\n\
        4 0 1 2 3\n5 4 5 6 7 8\n35.0\n";
    let mesh = load_bytes("scan.ply", text.as_bytes()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(mesh.vertex_count(), 9);
    assert_eq!(
        mesh.triangle_count(),
        2 + 3,
        "a quad and a pentagon, fanned"
    );
    assert!(mesh.stats.normals_computed);
    // uchar colours are sRGB codes: shown as their linear values.
    let colours = mesh.vertex_colours.as_deref().expect("the file's colours");
    assert_eq!(colours[0], Vec3::X);
    assert_eq!(colours[2], Vec3::Z);
    let grey = srgb_to_linear(9.0 / 255.0);
    assert_eq!(colours[3], Vec3::splat(grey));
    assert_eq!(colours[8], Vec3::ZERO);
    // Counter-clockwise seen from +z: the fan keeps the polygon's winding.
    assert!(
        mesh.normals.iter().all(|n| n.z > 0.99),
        "{:?}",
        mesh.normals
    );
}

#[test]
fn ply_binary_of_both_byte_orders_read_the_same() {
    let positions = [
        [0.0f32, 0.0, 0.0],
        [2.0, 0.0, 0.0],
        [0.0, 3.0, 0.0],
        [0.0, 0.0, 4.0],
    ];
    let faces = [[0i32, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
    let mut meshes = Vec::new();
    for (format, big) in [("binary_little_endian", false), ("binary_big_endian", true)] {
        let mut bytes = ply_header(format, 4, 4, "").into_bytes();
        let put = |bytes: &mut Vec<u8>, word: [u8; 4]| bytes.extend_from_slice(&word);
        for p in positions {
            for v in p {
                put(
                    &mut bytes,
                    if big {
                        v.to_be_bytes()
                    } else {
                        v.to_le_bytes()
                    },
                );
            }
        }
        for f in faces {
            bytes.push(3);
            for i in f {
                put(
                    &mut bytes,
                    if big {
                        i.to_be_bytes()
                    } else {
                        i.to_le_bytes()
                    },
                );
            }
        }
        meshes.push(load_bytes("tetra.ply", &bytes).unwrap_or_else(|e| panic!("{format}: {e}")));
    }
    assert_eq!(meshes[0].positions, meshes[1].positions);
    assert_eq!(&meshes[0].triangles[..], &meshes[1].triangles[..]);
    assert_eq!(meshes[0].triangle_count(), 4);
    assert_eq!(meshes[0].positions[3], glam::Vec3::new(0.0, 0.0, 4.0));
}

#[test]
fn hostile_ply_and_stl_files_are_refused_naming_the_file() {
    let refused = |name: &str, bytes: &[u8], says: &str| {
        let e = load_bytes(name, bytes).expect_err("must be refused");
        assert!(e.to_string().contains(says), "{name}: {e}");
    };
    let body = "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
    // A count far past what the body holds: refused before anything is allocated.
    refused(
        "huge.ply",
        format!("{}{body}", ply_header("ascii", 4_000_000_000, 1, "")).as_bytes(),
        "more than the",
    );
    refused(
        "huge.ply",
        format!("{}{body}", ply_header("ascii", 3, usize::MAX / 2, "")).as_bytes(),
        "more than the",
    );
    // A binary body cut short.
    let mut cut = ply_header("binary_little_endian", 3, 1, "").into_bytes();
    cut.extend_from_slice(&[0u8; 30]);
    refused("cut.ply", &cut, "cut.ply");
    refused(
        "index.ply",
        format!(
            "{}0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n",
            ply_header("ascii", 3, 1, "")
        )
        .as_bytes(),
        "names vertex 7",
    );
    refused(
        "negative.ply",
        format!(
            "{}0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n",
            ply_header("ascii", 3, 1, "")
        )
        .as_bytes(),
        "names vertex -1",
    );
    refused(
        "nan.ply",
        format!(
            "{}0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n",
            ply_header("ascii", 3, 1, "")
        )
        .as_bytes(),
        "bad PLY 'vertex' data",
    );
    let mut nan = ply_header("binary_little_endian", 3, 1, "").into_bytes();
    for v in [0.0f32, 0.0, 0.0, f32::NAN, 0.0, 0.0, 0.0, 1.0, 0.0] {
        nan.extend_from_slice(&v.to_le_bytes());
    }
    nan.push(3);
    for i in [0i32, 1, 2] {
        nan.extend_from_slice(&i.to_le_bytes());
    }
    let nan = load_bytes("nan.ply", &nan).expect_err("NaN");
    assert!(matches!(nan.kind, MeshErrorKind::NonFinite { .. }), "{nan}");
    refused(
        "noend.ply",
        b"ply\nformat ascii 1.0\nelement vertex 3\n",
        "end_header",
    );
    refused("text.ply", b"solid cube\n", "not a PLY");
    refused(
        "points.ply",
        b"ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n1 1 1\n",
        "point cloud",
    );
    // STL: a binary count past the body, a short file, a broken ASCII facet.
    let mut stl = vec![0u8; 80];
    stl.extend_from_slice(&1000u32.to_le_bytes());
    stl.extend_from_slice(&[0u8; 100]);
    refused("cut.stl", &stl, "truncated");
    refused("short.stl", b"abc", "too short");
    refused(
        "broken.stl",
        b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 oops 0\nendloop\nendfacet\nendsolid x\n",
        "bad STL",
    );
    refused(
        "scan.xyz",
        b"1 2 3\n",
        "expected .obj, .gltf, .glb, .ply or .stl",
    );
}

#[test]
fn stl_ascii_and_a_binary_stl_whose_header_says_solid() {
    let ascii = "solid square\n\
        facet normal 0 0 1\n outer loop\n  vertex 0 0 0\n  vertex 1 0 0\n  vertex 1 1 0\n endloop\nendfacet\n\
        facet normal 0 0 1\n outer loop\n  vertex 0 0 0\n  vertex 1 1 0\n  vertex 0 1 0\n endloop\nendfacet\n\
        endsolid square\n";
    let square = load_bytes("square.stl", ascii.as_bytes()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!((square.vertex_count(), square.triangle_count()), (4, 2));
    // A `solid` line without a name, as some exporters write it.
    let unnamed = ascii.replacen("solid square", "solid", 1);
    let same = load_bytes("unnamed.stl", unnamed.as_bytes()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(same.positions, square.positions);
    assert!(square.normals.iter().all(|n| n.z > 0.99));
    // The same square written binary, with a header that begins "solid " as some CAD
    // exporters write.
    let mut binary = visage_mesh::export::stl_bytes(&square);
    binary[..12].copy_from_slice(b"solid square");
    let back = load_bytes("cad.stl", &binary).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(back.positions, square.positions);
    assert_eq!(&back.triangles[..], &square.triangles[..]);
}

fn load_bytes(name: &str, bytes: &[u8]) -> Result<Mesh, MeshError> {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join(name);
    std::fs::write(&path, bytes).expect("write");
    let result = Mesh::load(&path);
    if let Err(e) = &result {
        assert!(
            e.to_string().contains(name),
            "the error must name the file: {e}"
        );
    }
    result
}

#[test]
fn bad_inputs_give_clear_errors() {
    let kind = |r: Result<Mesh, MeshError>| r.expect_err("must fail").kind;
    assert_eq!(kind(load_bytes("empty.obj", b"")), MeshErrorKind::Empty);
    let junk: Vec<u8> = (0..4096u32)
        .map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8)
        .collect();
    assert!(matches!(
        kind(load_bytes("junk.obj", &junk)),
        MeshErrorKind::Malformed(_) | MeshErrorKind::Empty
    ));
    assert!(matches!(
        kind(load_bytes("junk.glb", &junk)),
        MeshErrorKind::Malformed(_)
    ));
    assert!(matches!(
        kind(load_bytes("junk.gltf", &junk)),
        MeshErrorKind::Malformed(_)
    ));
    assert_eq!(
        kind(load_bytes(
            "nan.obj",
            b"v 0 0 0\nv 1 0 0\nv 0 nan 0\nf 1 2 3\n"
        )),
        MeshErrorKind::NonFinite { vertex: 2 }
    );
    assert_eq!(
        kind(load_bytes(
            "inf.obj",
            b"v 0 0 0\nv 1 0 0\nv 0 inf 0\nf 1 2 3\n"
        )),
        MeshErrorKind::NonFinite { vertex: 2 }
    );
    assert_eq!(
        kind(load_bytes(
            "index.obj",
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 1000000000\n"
        )),
        MeshErrorKind::IndexOutOfRange {
            index: 1_000_000_000,
            vertex_count: 3
        }
    );
    assert!(matches!(
        kind(load_bytes("unknown.stl", b"solid x")),
        MeshErrorKind::Malformed(_)
    ));

    let glb = glb_bytes(&default_face());
    for cut in [glb.len() / 2, glb.len() - 7, 30, 12] {
        assert!(matches!(
            kind(load_bytes("truncated.glb", &glb[..cut])),
            MeshErrorKind::Malformed(_)
        ));
    }

    let escape =
        r#"{"asset":{"version":"2.0"},"buffers":[{"byteLength":12,"uri":"../../etc/passwd"}]}"#;
    assert_eq!(
        kind(load_bytes("escape.gltf", escape.as_bytes())),
        MeshErrorKind::OutsideFolder("../../etc/passwd".into())
    );
    let absolute =
        r#"{"asset":{"version":"2.0"},"buffers":[{"byteLength":12,"uri":"/etc/passwd"}]}"#;
    assert!(matches!(
        kind(load_bytes("abs.gltf", absolute.as_bytes())),
        MeshErrorKind::OutsideFolder(_)
    ));

    // A glTF whose index accessor points at a vertex that does not exist.
    let tri = shapes::fan(1.0, 3);
    let mut doc: serde_json::Value = serde_json::from_str(&gltf_text(&tri)).expect("json");
    let n = tri.triangle_count() * 3;
    let mut bytes = Vec::new();
    for _ in 0..n {
        bytes.extend_from_slice(&1_000_000_000u32.to_le_bytes());
    }
    let indices = doc["accessors"].as_array().map_or(0, Vec::len) - 1;
    doc["buffers"].as_array_mut().expect("buffers").push(serde_json::json!({
        "byteLength": bytes.len(),
        "uri": format!("data:application/octet-stream;base64,{}", base64::engine::general_purpose::STANDARD.encode(&bytes))
    }));
    doc["bufferViews"]
        .as_array_mut()
        .expect("views")
        .push(serde_json::json!({"buffer": 1, "byteLength": bytes.len()}));
    let views = doc["bufferViews"].as_array().map_or(0, Vec::len) - 1;
    doc["accessors"][indices]["bufferView"] = serde_json::json!(views);
    assert!(matches!(
        kind(load_bytes("index.gltf", doc.to_string().as_bytes())),
        MeshErrorKind::IndexOutOfRange {
            index: 1_000_000_000,
            ..
        }
    ));
}

/// A GLB with `json` as its JSON chunk and `glb`'s binary chunk.
fn with_glb_json(glb: &[u8], json: &serde_json::Value) -> Vec<u8> {
    let word = |at: usize| u32::from_le_bytes([glb[at], glb[at + 1], glb[at + 2], glb[at + 3]]);
    let json_len = word(12) as usize;
    let bin = &glb[20 + json_len..];
    let mut text = json.to_string().into_bytes();
    while !text.len().is_multiple_of(4) {
        text.push(b' ');
    }
    let mut out = Vec::new();
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&((12 + 8 + text.len() + bin.len()) as u32).to_le_bytes());
    out.extend_from_slice(&(text.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&text);
    out.extend_from_slice(bin);
    out
}

#[test]
fn gltf_accessors_that_panicked_the_gltf_crates_are_refused() {
    // Both were found by mutating the project's own files: gltf 1.4 reaches
    // `unreachable!` reading float indices, and its validation indexes a POSITION
    // accessor past the end.
    let tri = shapes::fan(1.0, 3);
    let glb = glb_bytes(&tri);
    let json_len = u32::from_le_bytes([glb[12], glb[13], glb[14], glb[15]]) as usize;
    let doc: serde_json::Value = serde_json::from_slice(&glb[20..20 + json_len]).expect("json");
    assert!(load_bytes("plain.glb", &with_glb_json(&glb, &doc)).is_ok());

    let indices = doc["meshes"][0]["primitives"][0]["indices"]
        .as_u64()
        .expect("indexed") as usize;
    let mut float_indices = doc.clone();
    float_indices["accessors"][indices]["componentType"] = serde_json::json!(5126);
    let err = load_bytes("float-indices.glb", &with_glb_json(&glb, &float_indices))
        .expect_err("float indices are refused");
    assert!(
        err.to_string()
            .contains("indices must be unsigned integer scalars"),
        "{err}"
    );

    let mut far_position = doc.clone();
    far_position["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = serde_json::json!(99);
    let err = load_bytes("far-position.glb", &with_glb_json(&glb, &far_position))
        .expect_err("a missing accessor is refused");
    assert!(err.to_string().contains("names accessor 99"), "{err}");

    let mut int_positions = doc.clone();
    let position = doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"]
        .as_u64()
        .expect("positions") as usize;
    int_positions["accessors"][position]["componentType"] = serde_json::json!(5125);
    let err = load_bytes("int-positions.glb", &with_glb_json(&glb, &int_positions))
        .expect_err("integer positions are refused");
    assert!(err.to_string().contains("must be three floats"), "{err}");

    // Found by tests/fuzz.rs: an image with no source, which gltf 1.4 unwraps.
    let mut sourceless = doc.clone();
    sourceless["images"] = serde_json::json!([{"name": "skin"}]);
    sourceless["textures"] = serde_json::json!([{"source": 0}]);
    sourceless["materials"] =
        serde_json::json!([{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}]);
    sourceless["meshes"][0]["primitives"][0]["material"] = serde_json::json!(0);
    let err = load_bytes("sourceless.glb", &with_glb_json(&glb, &sourceless))
        .expect_err("an image without a source is refused");
    assert!(
        err.to_string().contains("neither a URI nor a buffer view"),
        "{err}"
    );
}

/// The default face with a colour per vertex, as a colour scanner gives it.
fn coloured_face() -> Mesh {
    let mut face = default_face();
    let colours: Vec<Vec3> = (0..face.vertex_count())
        .map(|v| {
            let code = |k: usize| srgb_to_linear(((v * 37 + k * 101) % 256) as f32 / 255.0);
            Vec3::new(code(0), code(1), code(2))
        })
        .collect();
    face.vertex_colours = Some(colours.into());
    face
}

#[test]
fn vertex_colours_are_exported_where_the_format_carries_them_and_read_back() {
    let dir = tempfile::tempdir().expect("temp dir");
    let face = coloured_face();
    let want = face.vertex_colours.as_deref().expect("colours");
    for name in ["face.obj", "face.gltf", "face.glb", "face.ply", "face.stl"] {
        let path = dir.path().join(name);
        visage_mesh::export::save(&face, &path).expect("export");
        let back = Mesh::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let Some(got) = back.vertex_colours.as_deref() else {
            assert!(name.ends_with("stl"), "{name}: colours lost");
            continue;
        };
        assert!(!name.ends_with("stl"), "STL has no vertex colours");
        // The same surface: vertices weld back in the same order.
        assert_eq!(got.len(), want.len(), "{name}");
        let worst = got
            .iter()
            .zip(want)
            .map(|(a, b)| (*a - *b).abs().max_element())
            .fold(0.0f32, f32::max);
        // PLY stores sRGB bytes (the codes these colours came from), OBJ sRGB text,
        // glTF linear floats: all give the colours back to float rounding.
        assert!(worst < 1e-5, "{name}: colours differ by {worst}");
    }
}

#[test]
fn vertex_colours_of_obj_and_float_ply_are_read_as_srgb() {
    let obj = "v 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 0 1 0 0.5 0.5 0.5\nf 1 2 3\n";
    let mesh = load_bytes("coloured.obj", obj.as_bytes()).unwrap_or_else(|e| panic!("{e}"));
    let colours = mesh
        .vertex_colours
        .as_deref()
        .expect("MeshLab's v x y z r g b");
    assert_eq!(colours[0], Vec3::X);
    assert_eq!(colours[2], Vec3::splat(srgb_to_linear(0.5)));
    let plain = load_bytes("plain.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").expect("obj");
    assert!(plain.vertex_colours.is_none());

    let ply = format!(
        "{}0 0 0 0.5 0.25 1\n1 0 0 0 0 0\n0 1 0 1 1 1\n3 0 1 2\n",
        ply_header(
            "ascii",
            3,
            1,
            "property float red\nproperty float green\nproperty float blue\n"
        )
    );
    let mesh = load_bytes("float.ply", ply.as_bytes()).unwrap_or_else(|e| panic!("{e}"));
    let colours = mesh.vertex_colours.as_deref().expect("float colours");
    assert_eq!(
        colours[0],
        Vec3::new(srgb_to_linear(0.5), srgb_to_linear(0.25), 1.0)
    );
    let nan = format!(
        "{}0 0 0 nan 0 0\n1 0 0 0 0 0\n0 1 0 1 1 1\n3 0 1 2\n",
        ply_header(
            "ascii",
            3,
            1,
            "property float red\nproperty float green\nproperty float blue\n"
        )
    );
    let err = load_bytes("nan.ply", nan.as_bytes()).expect_err("a NaN colour");
    assert!(err.to_string().contains("nan.ply"), "{err}");
}

#[test]
fn subdivision_blends_the_vertex_colours_of_each_edge() {
    let face = coloured_face();
    let fine = visage_mesh::subdivide::loop_subdivide(&face);
    let coarse = face.vertex_colours.as_deref().expect("colours");
    let colours = fine.vertex_colours.as_deref().expect("colours kept");
    assert_eq!(colours.len(), fine.vertex_count());
    assert_eq!(&colours[..coarse.len()], coarse, "old vertices keep theirs");
    // Coarse triangle t becomes fine triangles 4t..4t+4, the first [a, ab, ca]: the new
    // vertex of an edge takes the mean of its ends' colours.
    for t in [0usize, 1000, face.triangle_count() - 1] {
        let [a, b, c] = face.triangles[t].map(|v| coarse[v as usize]);
        let [_, ab, ca] = fine.triangles[4 * t].map(|v| colours[v as usize]);
        assert!((ab - (a + b) * 0.5).length() < 1e-6, "triangle {t}");
        assert!((ca - (c + a) * 0.5).length() < 1e-6, "triangle {t}");
    }
}
