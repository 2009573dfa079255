//! A parallel parser for the geometry of OBJ files that gives exactly what
//! `tobj::load_obj_buf` gives (the same models, vertices in the same order) or declines.
//!
//! It is hand-written because `tobj` reads line by line on one thread and hashes every
//! face corner into per-model maps: on a 193 MB, 1.13M-triangle scan that was 1.9 s of
//! `visage regions`' 3 s. Here line-aligned chunks of the file are parsed in parallel,
//! and the per-model de-duplication of positions, texcoords and normals looks indices
//! up in tables instead of hash maps.
//!
//! The semantics reproduced are tobj 4's with the loader's options (triangulated,
//! separate indices, points and lines ignored): a model per `o`/`g` and per `usemtl`
//! change inside one; per model the positions, texcoords and normals its faces use, in
//! order of first use; negative indices relative to the lines read so far; polygons as
//! fans; a `w` coordinate divided out. Whatever is not reproduced exactly — invalid
//! UTF-8, vertex colours, zero, unresolvable or out-of-range indices, any line tobj
//! rejects — makes [`parse`] return `None`, and the caller parses the file with tobj,
//! so errors and rare constructs keep tobj's behaviour and messages.

use std::collections::HashMap;
use std::io::Read;
use std::ops::Range;
use std::path::Path;

use rayon::prelude::*;

/// What `tobj::load_obj_buf` returns for a file: its models and its materials.
pub(crate) type Parsed = (
    Vec<tobj::Model>,
    Result<Vec<tobj::Material>, tobj::LoadError>,
);

/// Files smaller than this are parsed as one chunk (threads would cost more than they save).
const MIN_CHUNK_BYTES: usize = 1 << 18;

/// An index a face corner does not have (a `v//n` corner's texcoord).
const MISSING: u32 = u32::MAX;

/// The model name tobj gives before any `o`/`g` and for an `o`/`g` without a name.
const UNNAMED: &str = "unnamed_object";

/// Parses `bytes` as tobj would, calling `load_mtl` for each `mtllib` in file order;
/// `None` when the file needs tobj itself (see the module documentation).
pub(crate) fn parse(
    bytes: &[u8],
    load_mtl: impl Fn(&Path) -> tobj::MTLLoadResult,
) -> Option<Parsed> {
    let chunks = parse_chunks(bytes, chunk_bytes(bytes.len()))?;
    stitch(chunks, load_mtl)
}

/// [`parse`] on a file read block by block: one reused buffer instead of the whole file
/// in memory (faulting in a fresh 193 MB buffer costs more than parsing it on this
/// class of machine), no larger than the `len_hint` bytes the file is expected to hold
/// (plus one, to see its end in one read). `Ok(None)` when the file needs tobj.
pub(crate) fn parse_reader(
    reader: &mut impl Read,
    len_hint: u64,
    load_mtl: impl Fn(&Path) -> tobj::MTLLoadResult,
) -> std::io::Result<Option<Parsed>> {
    let block = usize::try_from(len_hint.saturating_add(1))
        .map_or(READ_BLOCK_BYTES, |n| n.min(READ_BLOCK_BYTES));
    parse_blocks(reader, block, load_mtl)
}

/// [`parse_reader`] with blocks of `block_bytes` (tests use tiny ones).
fn parse_blocks(
    reader: &mut impl Read,
    block_bytes: usize,
    load_mtl: impl Fn(&Path) -> tobj::MTLLoadResult,
) -> std::io::Result<Option<Parsed>> {
    let mut buffer = vec![0u8; block_bytes.max(1)];
    // Bytes at the start of `buffer` that are the beginning of a line not yet parsed.
    let mut carried = 0;
    let mut chunks = Vec::new();
    loop {
        let filled = carried + super::obj_loader::read_up_to(reader, &mut buffer[carried..])?;
        let at_end = filled < buffer.len();
        let lines_end = if at_end {
            filled
        } else {
            match buffer[..filled].iter().rposition(|&b| b == b'\n') {
                Some(i) => i + 1,
                None => {
                    // One line longer than the buffer: read on with a larger one.
                    carried = filled;
                    buffer.resize(2 * buffer.len(), 0);
                    continue;
                }
            }
        };
        let Some(parsed) = parse_chunks(&buffer[..lines_end], chunk_bytes(lines_end)) else {
            return Ok(None);
        };
        chunks.extend(parsed);
        if at_end {
            return Ok(stitch(chunks, load_mtl));
        }
        buffer.copy_within(lines_end..filled, 0);
        carried = filled - lines_end;
    }
}

/// Bytes read at a time by [`parse_reader`].
const READ_BLOCK_BYTES: usize = 16 << 20;

/// The chunk size that gives each thread a few chunks (for balance), but not tiny ones.
fn chunk_bytes(len: usize) -> usize {
    len.div_ceil(4 * rayon::current_num_threads())
        .max(MIN_CHUNK_BYTES)
}

/// Parses line-aligned chunks of about `chunk_bytes` in parallel, in file order.
fn parse_chunks(bytes: &[u8], chunk_bytes: usize) -> Option<Vec<Chunk>> {
    line_aligned_chunks(bytes, chunk_bytes)
        .par_iter()
        .map(|chunk| parse_chunk(chunk))
        .collect()
}

/// Splits `bytes` into pieces of at least `chunk_bytes` that end just after a newline
/// (the last one at the end of the file).
fn line_aligned_chunks(bytes: &[u8], chunk_bytes: usize) -> Vec<&[u8]> {
    let mut chunks = Vec::new();
    let mut rest = bytes;
    while !rest.is_empty() {
        let at = chunk_bytes.max(1).min(rest.len());
        let end = rest[at..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(rest.len(), |i| at + i + 1);
        let (chunk, tail) = rest.split_at(end);
        chunks.push(chunk);
        rest = tail;
    }
    chunks
}

/// A face corner's 0-based position, texcoord and normal indices; [`MISSING`] where absent.
type Corner = [u32; 3];

/// A line that starts or names a model, or loads or selects materials.
enum EventKind {
    /// `o` or `g`: the name of the models that follow.
    Name(String),
    /// `mtllib`: a material library to load.
    MaterialLibrary(String),
    /// `usemtl`: the material of the faces that follow.
    UseMaterial(String),
}

/// An event and where in its chunk it happened.
struct Event {
    kind: EventKind,
    /// Faces of the chunk before it.
    face: usize,
    /// `v`, `vt` and `vn` lines of the chunk before it.
    counts: [usize; 3],
}

/// A negative (relative) index, known only relative to its chunk until the chunks before
/// it are counted.
struct RelativeIndex {
    corner: usize,
    /// 0 position, 1 texcoord, 2 normal.
    component: usize,
    /// The index relative to the chunk's first line of that kind (may be negative).
    local: i64,
}

/// What one chunk of lines holds, in file order.
#[derive(Default)]
struct Chunk {
    positions: Vec<f32>,
    texcoords: Vec<f32>,
    normals: Vec<f32>,
    /// Corners of each face (`f` or `l`), points and lines included: tobj counts them
    /// when it decides whether a model has begun.
    face_sizes: Vec<u32>,
    /// The corners of the faces with three or more.
    corners: Vec<Corner>,
    relative: Vec<RelativeIndex>,
    events: Vec<Event>,
}

impl Chunk {
    fn counts(&self) -> [usize; 3] {
        [
            self.positions.len() / 3,
            self.texcoords.len() / 2,
            self.normals.len() / 3,
        ]
    }
}

/// Parses one chunk's lines (split as `BufRead::lines` splits them).
fn parse_chunk(bytes: &[u8]) -> Option<Chunk> {
    // tobj fails on invalid UTF-8; chunks end at a newline, which no UTF-8 sequence
    // contains, so each chunk is valid exactly when the file is.
    let text = std::str::from_utf8(bytes).ok()?;
    let ascii = bytes.is_ascii();
    let mut chunk = Chunk::default();
    for line in text.split_inclusive('\n') {
        let line = match line.strip_suffix('\n') {
            Some(line) => line.strip_suffix('\r').unwrap_or(line),
            None => line,
        };
        if ascii {
            parse_line(line, AsciiWords(line), &mut chunk)?;
        } else {
            parse_line(line, line.split_whitespace(), &mut chunk)?;
        }
    }
    Some(chunk)
}

/// `str::split_whitespace` for ASCII text (as fast as a byte loop): splits at the ASCII
/// characters that `char::is_whitespace` accepts.
struct AsciiWords<'a>(&'a str);

impl<'a> Iterator for AsciiWords<'a> {
    type Item = &'a str;

    fn next(&mut self) -> Option<&'a str> {
        let is_space = |b: &u8| matches!(b, b' ' | b'\t' | b'\n' | 0x0b | 0x0c | b'\r');
        let bytes = self.0.as_bytes();
        let start = bytes.iter().position(|b| !is_space(b))?;
        let end = bytes[start..]
            .iter()
            .position(is_space)
            .map_or(bytes.len(), |i| start + i);
        // Both ends are at ASCII bytes, so at character boundaries.
        let word = self.0.get(start..end)?;
        self.0 = self.0.get(end..)?;
        Some(word)
    }
}

/// Parses one line, split into `words`, into `chunk`; `None` where tobj fails or does
/// something not reproduced.
fn parse_line<'a>(
    line: &str,
    mut words: impl Iterator<Item = &'a str>,
    chunk: &mut Chunk,
) -> Option<()> {
    let float = |word: Option<&str>| word?.parse::<f32>().ok();
    match words.next() {
        Some("v") => {
            let mut p = [
                float(words.next())?,
                float(words.next())?,
                float(words.next())?,
            ];
            match (words.next(), words.next()) {
                (None, _) => {}
                (Some(w), None) => {
                    let w = float(Some(w))?;
                    if w == 0.0 {
                        return None;
                    }
                    p.iter_mut().for_each(|c| *c /= w);
                }
                // Vertex colours (or too many or too few values).
                _ => return None,
            }
            chunk.positions.extend_from_slice(&p);
        }
        Some("vt") => {
            let uv = [float(words.next())?, float(words.next())?];
            chunk.texcoords.extend_from_slice(&uv);
        }
        Some("vn") => {
            let n = [
                float(words.next())?,
                float(words.next())?,
                float(words.next())?,
            ];
            chunk.normals.extend_from_slice(&n);
        }
        Some("f") | Some("l") => {
            let counts = chunk.counts();
            let first_corner = chunk.corners.len();
            let first_relative = chunk.relative.len();
            for word in words {
                let corner = parse_corner(word, counts, chunk.corners.len(), &mut chunk.relative)?;
                chunk.corners.push(corner);
            }
            let size = chunk.corners.len() - first_corner;
            if size == 0 {
                return None;
            }
            if size < 3 {
                // A point or a line: ignored, but it still counts as a face.
                chunk.corners.truncate(first_corner);
                chunk.relative.truncate(first_relative);
            }
            chunk.face_sizes.push(u32::try_from(size).ok()?);
        }
        Some("o") | Some("g") => {
            // tobj names the model by the line after its first character.
            let first = line.chars().next().map_or(0, char::len_utf8);
            let name = line.get(first..).unwrap_or_default().trim();
            let name = if name.is_empty() { UNNAMED } else { name };
            push_event(chunk, EventKind::Name(name.to_owned()));
        }
        Some("mtllib") => {
            let file = line.split_once(' ').unwrap_or_default().1.trim();
            push_event(chunk, EventKind::MaterialLibrary(file.to_owned()));
        }
        Some("usemtl") => {
            let name = line.split_once(' ').unwrap_or_default().1.trim();
            if name.is_empty() {
                return None;
            }
            push_event(chunk, EventKind::UseMaterial(name.to_owned()));
        }
        // Blank lines, comments and everything tobj ignores (`s`, `vp`, ...).
        _ => {}
    }
    Some(())
}

fn push_event(chunk: &mut Chunk, kind: EventKind) {
    chunk.events.push(Event {
        kind,
        face: chunk.face_sizes.len(),
        counts: chunk.counts(),
    });
}

/// Parses `v`, `v/t`, `v//n` or `v/t/n`; a negative index is recorded in `relative`
/// (resolved once the chunks before are counted) against the chunk's `counts` so far.
fn parse_corner(
    word: &str,
    counts: [usize; 3],
    corner_index: usize,
    relative: &mut Vec<RelativeIndex>,
) -> Option<Corner> {
    let mut corner = [MISSING; 3];
    let mut relative_position = false;
    for (component, part) in word.split('/').enumerate() {
        // tobj skips empty parts wherever they are and refuses a fourth number.
        if part.is_empty() {
            continue;
        }
        let slot = corner.get_mut(component)?;
        let value = parse_index(part)?;
        if value > 0 {
            *slot = u32::try_from(value - 1).ok().filter(|&i| i != MISSING)?;
        } else if value < 0 {
            relative.push(RelativeIndex {
                corner: corner_index,
                component,
                local: i64::try_from(counts[component]).ok()? + value,
            });
            *slot = 0;
            relative_position |= component == 0;
        } else {
            // tobj reads index 0 as "absent", which is an error for a position.
            return None;
        }
    }
    (corner[0] != MISSING || relative_position).then_some(corner)
}

/// An OBJ index as `isize::from_str` reads it, limited to 18 digits (more is out of range
/// of any file this parser accepts).
fn parse_index(text: &str) -> Option<i64> {
    let (negative, digits) = match text.as_bytes() {
        [b'-', rest @ ..] => (true, rest),
        [b'+', rest @ ..] => (false, rest),
        digits => (false, digits),
    };
    if digits.is_empty() || digits.len() > 18 {
        return None;
    }
    let mut value = 0i64;
    for &d in digits {
        if !d.is_ascii_digit() {
            return None;
        }
        value = value * 10 + i64::from(d - b'0');
    }
    Some(if negative { -value } else { value })
}

/// The material libraries read so far, merged as tobj merges them.
#[derive(Default)]
struct MaterialLibraries {
    materials: Vec<tobj::Material>,
    by_name: HashMap<String, usize>,
    last_error: Option<tobj::LoadError>,
}

impl MaterialLibraries {
    fn merge(&mut self, library: tobj::MTLLoadResult) {
        match library {
            Ok((materials, by_name)) => {
                let offset = self.materials.len();
                self.materials.extend(materials);
                for (name, index) in by_name {
                    self.by_name.insert(name, index + offset);
                }
            }
            Err(e) => self.last_error = Some(e),
        }
    }

    fn into_result(self) -> Result<Vec<tobj::Material>, tobj::LoadError> {
        match self.last_error {
            Some(e) if self.materials.is_empty() => Err(e),
            _ => Ok(self.materials),
        }
    }
}

/// Faces of one chunk that belong to the model being gathered.
struct Segment {
    chunk: usize,
    faces: Range<usize>,
    first_corner: usize,
}

/// Model-local indices of one attribute (positions, texcoords or normals): a table over
/// the file's indices instead of tobj's hash map, cleared after each model.
struct LocalIndices {
    local: Vec<u32>,
    used: Vec<u32>,
}

impl LocalIndices {
    fn new(count: usize) -> Self {
        Self {
            local: vec![MISSING; count],
            used: Vec::new(),
        }
    }

    /// The model's index for file index `global` (< the table's size), and whether it is
    /// new to the model.
    fn get(&mut self, global: u32) -> Option<(u32, bool)> {
        let slot = self.local.get_mut(global as usize)?;
        if *slot != MISSING {
            return Some((*slot, false));
        }
        *slot = u32::try_from(self.used.len()).ok()?;
        self.used.push(global);
        Some((*slot, true))
    }

    fn clear(&mut self) {
        for &global in &self.used {
            self.local[global as usize] = MISSING;
        }
        self.used.clear();
    }
}

/// The file's attributes and the model-local tables over them.
struct Attributes {
    values: [Vec<f32>; 3],
    tables: [LocalIndices; 3],
}

/// Floats per position, texcoord and normal.
const WIDTH: [usize; 3] = [3, 2, 3];

impl LocalIndices {
    /// Adds file index `global` of attribute `kind` (its `values`) to the model's
    /// `out` if new; returns its model index.
    fn add(&mut self, global: u32, kind: usize, values: &[f32], out: &mut Vec<f32>) -> Option<u32> {
        let (local, new) = self.get(global)?;
        if new {
            let at = global as usize * WIDTH[kind];
            out.extend_from_slice(values.get(at..at + WIDTH[kind])?);
        }
        Some(local)
    }
}

impl Attributes {
    fn clear(&mut self) {
        self.tables.iter_mut().for_each(LocalIndices::clear);
    }
}

/// Joins the chunks in file order: resolves relative indices, splits models where tobj
/// does, and builds each model's mesh.
fn stitch(
    mut chunks: Vec<Chunk>,
    load_mtl: impl Fn(&Path) -> tobj::MTLLoadResult,
) -> Option<Parsed> {
    let mut offsets = Vec::with_capacity(chunks.len());
    let mut total = [0usize; 3];
    for chunk in &chunks {
        offsets.push(total);
        let counts = chunk.counts();
        for k in 0..3 {
            total[k] += counts[k];
        }
    }
    for (chunk, offset) in chunks.iter_mut().zip(&offsets) {
        for r in &chunk.relative {
            let global = i64::try_from(offset[r.component]).ok()? + r.local;
            let index = u32::try_from(global).ok().filter(|&i| i != MISSING)?;
            *chunk.corners.get_mut(r.corner)?.get_mut(r.component)? = index;
        }
    }
    let concat = |part: fn(&Chunk) -> &Vec<f32>| -> Vec<f32> {
        let mut all = Vec::with_capacity(chunks.iter().map(|c| part(c).len()).sum());
        chunks.iter().for_each(|c| all.extend_from_slice(part(c)));
        all
    };
    let mut attributes = Attributes {
        values: [
            concat(|c| &c.positions),
            concat(|c| &c.texcoords),
            concat(|c| &c.normals),
        ],
        tables: total.map(LocalIndices::new),
    };

    let mut state = Models {
        models: Vec::new(),
        name: UNNAMED.to_owned(),
        material: None,
        segments: Vec::new(),
        faces: 0,
    };
    let mut libraries = MaterialLibraries::default();
    for (index, chunk) in chunks.iter().enumerate() {
        let mut face = 0;
        let mut corner = 0;
        let chunk_end = (chunk.face_sizes.len(), chunk.counts());
        let events = chunk
            .events
            .iter()
            .map(|e| (Some(&e.kind), e.face, e.counts))
            .chain([(None, chunk_end.0, chunk_end.1)]);
        for (kind, at, counts) in events {
            if at > face {
                state.segments.push(Segment {
                    chunk: index,
                    faces: face..at,
                    first_corner: corner,
                });
                state.faces += at - face;
                corner += chunk.face_sizes[face..at]
                    .iter()
                    .filter(|&&s| s >= 3)
                    .map(|&s| s as usize)
                    .sum::<usize>();
                face = at;
            }
            let mut now = offsets[index];
            for k in 0..3 {
                now[k] += counts[k];
            }
            match kind {
                None => {}
                Some(EventKind::Name(name)) => {
                    if state.faces > 0 {
                        state.finish_model(&chunks, &mut attributes, now)?;
                    }
                    state.name.clone_from(name);
                }
                Some(EventKind::MaterialLibrary(file)) => {
                    libraries.merge(load_mtl(Path::new(file)))
                }
                Some(EventKind::UseMaterial(name)) => {
                    let material = libraries.by_name.get(name).copied();
                    if material != state.material && state.faces > 0 {
                        state.finish_model(&chunks, &mut attributes, now)?;
                    }
                    state.material = material;
                }
            }
        }
    }
    // tobj always ends with a model, even an empty one.
    state.finish_model(&chunks, &mut attributes, total)?;
    Some((state.models, libraries.into_result()))
}

/// The models built so far and the one being gathered.
struct Models {
    models: Vec<tobj::Model>,
    name: String,
    material: Option<usize>,
    segments: Vec<Segment>,
    /// Faces gathered, points and lines included.
    faces: usize,
}

impl Models {
    /// Builds the gathered faces into a model, with the lines read so far (`counts`).
    /// Positions, texcoords and normals are numbered independently, so each attribute's
    /// pass over the corners runs on its own thread.
    fn finish_model(
        &mut self,
        chunks: &[Chunk],
        attributes: &mut Attributes,
        counts: [usize; 3],
    ) -> Option<()> {
        let corners: usize = self
            .segments
            .iter()
            .filter_map(|s| chunks.get(s.chunk)?.face_sizes.get(s.faces.clone()))
            .flatten()
            .map(|&size| 3 * (size as usize).saturating_sub(2))
            .sum();
        let [positions, texcoords, normals] = &attributes.values;
        let [position_table, texcoord_table, normal_table] = &mut attributes.tables;
        let segments = &self.segments;
        let pass = |kind: usize, values: &[f32], table: &mut LocalIndices| {
            number_corners(segments, chunks, kind, values, table, corners, counts)
        };
        let (position_pass, (texcoord_pass, normal_pass)) = rayon::join(
            || pass(0, positions, position_table),
            || {
                rayon::join(
                    || pass(1, texcoords, texcoord_table),
                    || pass(2, normals, normal_table),
                )
            },
        );
        let (indices, positions) = position_pass?;
        let (texcoord_indices, texcoords) = texcoord_pass?;
        let (normal_indices, normals) = normal_pass?;
        let mesh = tobj::Mesh {
            material_id: self.material,
            indices,
            positions,
            texcoord_indices,
            texcoords,
            normal_indices,
            normals,
            ..Default::default()
        };
        attributes.clear();
        self.models.push(tobj::Model::new(mesh, self.name.clone()));
        self.segments.clear();
        self.faces = 0;
        Some(())
    }
}

/// One attribute's model indices for every triangle corner of `segments` (fans, as
/// tobj triangulates) and its values in order of first use, as tobj's
/// `add_vertex_multi_index` numbers them; `counts` are the lines read when the model
/// ends (tobj checks against those). No indices where the attribute has no lines yet.
fn number_corners(
    segments: &[Segment],
    chunks: &[Chunk],
    kind: usize,
    values: &[f32],
    table: &mut LocalIndices,
    corners: usize,
    counts: [usize; 3],
) -> Option<(Vec<u32>, Vec<f32>)> {
    let (mut indices, mut out) = (Vec::new(), Vec::new());
    if kind != 0 && counts[kind] == 0 {
        // Without any such lines yet, tobj ignores the corners' indices.
        return Some((indices, out));
    }
    indices.reserve_exact(corners);
    for segment in segments {
        let chunk = chunks.get(segment.chunk)?;
        let mut corner = segment.first_corner;
        for &size in chunk.face_sizes.get(segment.faces.clone())? {
            let size = size as usize;
            if size < 3 {
                continue;
            }
            let face = chunk.corners.get(corner..corner + size)?;
            corner += size;
            for i in 1..size - 1 {
                for c in [face[0], face[i], face[i + 1]] {
                    let global = c[kind];
                    let index = match (global, indices.last()) {
                        // A corner without one repeats the previous corner's, or the
                        // model's first corner takes the file's first (never a position).
                        (MISSING, _) if kind == 0 => return None,
                        (MISSING, Some(&last)) => last,
                        (MISSING, None) => table.add(0, kind, values, &mut out)?,
                        (global, _) if (global as usize) < counts[kind] => {
                            table.add(global, kind, values, &mut out)?
                        }
                        _ => return None,
                    };
                    indices.push(index);
                }
            }
        }
    }
    Some((indices, out))
}

#[cfg(test)]
mod tests {
    use std::path::{Path, PathBuf};

    use proptest::prelude::*;

    use super::*;
    use crate::obj_loader::{load_mtl, parse_with_tobj};

    /// What the loader uses of a parse, printed: every model in full, and the name and
    /// maps of each material (a material's other parameters sit in a hash map whose
    /// order differs between two reads of the same library).
    fn summary(parsed: &Parsed) -> String {
        let (models, materials) = parsed;
        let materials = materials.as_ref().map(|list| {
            list.iter()
                .map(|m| {
                    (
                        m.name.clone(),
                        m.diffuse_texture.clone(),
                        m.specular_texture.clone(),
                    )
                })
                .collect::<Vec<_>>()
        });
        format!("{models:?}\n{materials:?}")
    }

    /// Parses `bytes` (as if read from `path`) with tobj and with this parser, whole,
    /// in chunks of several sizes and read in blocks of several sizes; every parse this
    /// parser accepts must equal tobj's. Returns whether the whole-file parse accepted.
    fn compare(path: &Path, bytes: &[u8], chunk_sizes: &[usize], block_sizes: &[usize]) -> bool {
        let expected = parse_with_tobj(path, bytes).map(|p| summary(&p));
        let loader = |mtl: &Path| load_mtl(path, mtl);
        let mut parses = vec![("whole".to_string(), parse(bytes, loader))];
        for &size in chunk_sizes {
            let parsed = parse_chunks(bytes, size).and_then(|c| stitch(c, loader));
            parses.push((format!("chunks of {size}"), parsed));
        }
        for &size in block_sizes {
            let parsed = parse_blocks(&mut &bytes[..], size, loader).expect("reads");
            parses.push((format!("blocks of {size}"), parsed));
        }
        let accepted = parses[0].1.is_some();
        for (how, parsed) in parses {
            assert_eq!(
                parsed.is_some(),
                accepted,
                "{}: {how} accepted differently",
                path.display()
            );
            if let Some(parsed) = parsed {
                match &expected {
                    Ok(expected) => {
                        assert_eq!(&summary(&parsed), expected, "{}: {how}", path.display())
                    }
                    Err(e) => panic!("{}: {how} accepted what tobj refuses: {e}", path.display()),
                }
            }
        }
        accepted
    }

    /// [`compare`] on text that must take the fast path.
    fn assert_fast(name: &str, text: &str) {
        let path = Path::new("/nonexistent").join(name);
        assert!(
            compare(&path, text.as_bytes(), &[1, 7, 64], &[1, 5, 64]),
            "{name}: declined"
        );
    }

    #[test]
    fn handwritten_files_parse_as_tobj_parses_them() {
        let quad = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 2 0\nv 5 5 5\n";
        assert_fast(
            "groups.obj",
            &format!("{quad}g a\nf 1 2 3\ng b\nf 1 3 4\nf 2 3 4\n"),
        );
        assert_fast(
            "shared_and_unused.obj",
            &format!("{quad}o x\nf 4 3 2\ng y\nf 2 3 5\n"),
        );
        assert_fast(
            "quads_ngons.obj",
            &format!("{quad}f 1 2 3 4\nf 1 2 3 4 5\nf 5 4 3 2 1 6\n"),
        );
        assert_fast(
            "relative.obj",
            "v 0 0 0\nv 1 0 0\nvt 0 0\nvt 1 1\nvn 0 0 1\nv 0 1 0\nf -3/-2/-1 -2/-1/-1 -1/-2/-1\n\
             v 2 2 0\nvn 0 1 0\nf -1/1/-1 -2/2/1 -3/1/-2\n",
        );
        assert_fast(
            "corners.obj",
            &format!(
                "{quad}vt 0 0\nvt 1 0\nvn 0 0 1\nvn 1 0 0\nf 1//1 2//2 3//1\nf 1/1 2/2 3/1\nf 1/2/ 2/1/2/ 3///\n"
            ),
        );
        // Corners without a texcoord among ones with: tobj repeats the last, or takes the
        // file's first for a model's first corner.
        assert_fast(
            "missing.obj",
            &format!("{quad}vt 0 0\nvt 1 1\nf 1 2/2 3\ng b\nf 2/2 3 4/1\n"),
        );
        assert_fast(
            "layout.obj",
            &format!(
                "# comment\r\n\r\n{}s 1\r\nl 1 2\r\nf 3\r\n  g  spaced name \r\nf 1 2 3\r\ng\r\nf\t2 3\t4 \r\n#end",
                quad.replace('\n', "\r\n")
            ),
        );
        assert_fast("no_newline.obj", &format!("{quad}f 1 2 3"));
        assert_fast(
            "homogeneous.obj",
            "v 2 4 6 2\nv 1 0 0 0.5\nv 0 1 0 1\nf 1 2 3\n",
        );
        assert_fast("forward.obj", "f 1 2 3\nv 0 0 0\nv 1 0 0\nv 0 1 0\n");
        // The last group has no faces: tobj still ends with an empty model.
        assert_fast("trailing_group.obj", &format!("{quad}f 1 2 3\ng empty\n"));
        // Points and lines start a model of their own, an empty one.
        assert_fast(
            "lines_only_group.obj",
            &format!("{quad}g a\nl 1 2\ng b\nf 1 2 3\n"),
        );
        assert_fast(
            "unnamed_mtl.obj",
            &format!("{quad}usemtl a\nf 1 2 3\nusemtl b\nf 1 3 4\n"),
        );
        assert_fast(
            "names.obj",
            &format!("{quad}g tête\nf 1 2 3\ng a\u{a0}b\nf 2 3 4\n"),
        );
        assert_fast("empty.obj", "");
        assert_fast("blank.obj", "\n\n# nothing\n");
    }

    #[test]
    fn material_switches_split_models_as_tobj_does() {
        let dir = tempfile::tempdir().expect("temp dir");
        std::fs::write(
            dir.path().join("m.mtl"),
            "newmtl skin\nKd 1 1 1\nmap_Kd skin.png\nnewmtl lips\nKd 1 0 0\n",
        )
        .expect("write");
        let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nusemtl skin\nf 1 2 3\nmtllib m.mtl\n\
                    usemtl skin\nf 1 2 3\ng face\nusemtl lips\nf 2 4 3\nusemtl lips\nf 1 2 4\n\
                    usemtl skin\nf 1 3 4\nusemtl nothing\nf 1 2 3\nmtllib missing.mtl\nusemtl lips\nf 2 3 4\n";
        let path = dir.path().join("m.obj");
        assert!(
            compare(&path, text.as_bytes(), &[1, 30], &[1, 17]),
            "declined"
        );
        let (models, materials) = parse(text.as_bytes(), |mtl| load_mtl(&path, mtl)).expect("fast");
        assert_eq!(materials.expect("materials").len(), 2);
        let ids: Vec<_> = models
            .iter()
            .map(|m| (m.name.as_str(), m.mesh.material_id))
            .collect();
        assert_eq!(
            ids,
            [
                ("unnamed_object", None),
                ("unnamed_object", Some(0)),
                ("face", Some(1)),
                ("face", Some(0)),
                ("face", None),
                ("face", Some(1))
            ]
        );
        // A library that cannot be read, and nothing else: tobj's error is kept.
        assert!(compare(
            &path,
            b"mtllib missing.mtl\nv 0 0 0\nf 1 1 1\n",
            &[4],
            &[4]
        ));
    }

    #[test]
    fn what_tobj_treats_specially_or_refuses_falls_back() {
        let tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
        for (name, text) in [
            ("zero.obj", format!("{tri}f 0 1 2\n")),
            ("zero_texcoord.obj", format!("{tri}vt 0 0\nf 1/0 2/1 3/1\n")),
            ("out_of_range.obj", format!("{tri}f 1 2 4\n")),
            (
                "texcoord_out_of_range.obj",
                format!("{tri}vt 0 0\nf 1/2 2/1 3/1\n"),
            ),
            ("relative_before_start.obj", format!("{tri}f -4 1 2\n")),
            ("huge.obj", format!("{tri}f 1 2 99999999999999999999999\n")),
            ("colours.obj", format!("{tri}v 0 0 1 1 0 0\nf 1 2 4\n")),
            ("w_zero.obj", format!("{tri}v 1 1 1 0\nf 1 2 4\n")),
            ("bad_number.obj", format!("{tri}v 1 x 1\nf 1 2 3\n")),
            ("empty_face.obj", format!("{tri}f\nf 1 2 3\n")),
            ("four_indices.obj", format!("{tri}f 1/1/1/1 2 3\n")),
            ("no_material_name.obj", format!("{tri}usemtl\nf 1 2 3\n")),
        ] {
            let path = Path::new("/nonexistent").join(name);
            assert!(
                !compare(&path, text.as_bytes(), &[3], &[3]),
                "{name}: accepted"
            );
        }
        let mut not_utf8 = tri.as_bytes().to_vec();
        not_utf8.extend_from_slice(b"# \xff\nf 1 2 3\n");
        assert!(!compare(Path::new("/x/bytes.obj"), &not_utf8, &[3], &[3]));
    }

    #[test]
    fn ascii_words_split_as_split_whitespace() {
        let text: String = (0u8..128)
            .map(char::from)
            .chain("a  b\t\x0bc\x0c\r d ".chars())
            .collect();
        assert_eq!(
            AsciiWords(&text).collect::<Vec<_>>(),
            text.split_whitespace().collect::<Vec<_>>()
        );
    }

    fn shared_assets() -> Option<PathBuf> {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/assets");
        if dir.is_dir() {
            Some(dir)
        } else {
            eprintln!(
                "SKIPPED: {} is absent; the shared OBJs were not compared",
                dir.display()
            );
            None
        }
    }

    #[test]
    fn shared_and_exported_objs_take_the_fast_path_and_match_tobj() {
        let mut files = Vec::new();
        if let Some(assets) = shared_assets() {
            for sub in ["makehuman", "mediapipe", "scans/ict", "scans/leeperrysmith"] {
                for entry in std::fs::read_dir(assets.join(sub)).expect("asset folder") {
                    let path = entry.expect("entry").path();
                    if path.extension().is_some_and(|e| e == "obj") {
                        files.push(path);
                    }
                }
            }
            assert!(files.len() >= 6, "expected the six shared OBJs: {files:?}");
        }
        let dir = tempfile::tempdir().expect("temp dir");
        let exported = dir.path().join("face.obj");
        crate::export::save(&crate::default_face::default_face(), &exported).expect("export");
        files.push(exported);
        for path in &files {
            let bytes = std::fs::read(path).expect("read");
            assert!(
                compare(path, &bytes, &[4096, 1 << 16], &[5000]),
                "{}: declined",
                path.display()
            );
        }
        let embedded = crate::default_face::DEFAULT_FACE_OBJ.as_bytes();
        assert!(compare(
            Path::new("default_face.obj"),
            embedded,
            &[1 << 12],
            &[1 << 14]
        ));
    }

    /// `VISAGE_OBJ_COMPARE=FILE.obj cargo test -p visage-mesh --release -- --ignored`:
    /// the same comparison on a file of one's own (a dense scan, say).
    #[test]
    #[ignore = "needs VISAGE_OBJ_COMPARE"]
    fn a_named_file_matches_tobj() {
        let path = PathBuf::from(std::env::var("VISAGE_OBJ_COMPARE").expect("VISAGE_OBJ_COMPARE"));
        let bytes = std::fs::read(&path).expect("read");
        assert!(compare(&path, &bytes, &[], &[READ_BLOCK_BYTES]), "declined");
    }

    /// Eight positions, texcoords and normals, so that indices 1..=8 and -8..=-1 exist.
    fn preamble() -> String {
        (0..8)
            .map(|i| format!("v {i} {} 0\nvt 0.{i} 0.5\nvn 0 {i} 1\n", i % 3))
            .collect()
    }

    /// A corner in one of the forms; `wild` adds zero, out-of-range and empty indices.
    fn corner(wild: bool) -> impl Strategy<Value = String> {
        let index = if wild {
            prop_oneof![
                6 => (1i32..=8).prop_map(|i| i.to_string()),
                2 => (-8i32..=-1).prop_map(|i| i.to_string()),
                1 => (-10i32..=10).prop_map(|i| i.to_string()),
                1 => Just("+2".to_string()),
            ]
            .boxed()
        } else {
            prop_oneof![
                (1i32..=8).prop_map(|i| i.to_string()),
                (-8i32..=-1).prop_map(|i| i.to_string())
            ]
            .boxed()
        };
        let forms = if wild { 0..5u8 } else { 0..4u8 };
        (index.clone(), index.clone(), index, forms).prop_map(|(v, t, n, form)| match form {
            0 => v,
            1 => format!("{v}/{t}"),
            2 => format!("{v}//{n}"),
            3 => format!("{v}/{t}/{n}"),
            _ => format!("/{t}/{n}"),
        })
    }

    /// Lines tobj reads without complaint, in every form the fast path handles.
    fn clean_line() -> impl Strategy<Value = String> {
        prop_oneof![
            2 => (-64i32..64).prop_map(|i| format!("v {} 1 2", i as f32 / 8.0)),
            1 => (1i32..9).prop_map(|w| format!("v 1 2 3 {w}")),
            1 => Just("vt 0.25 0.75".to_string()),
            1 => Just("vn 0 1 0".to_string()),
            6 => prop::collection::vec(corner(false), 3..7).prop_map(|c| format!("f {}", c.join(" "))),
            2 => prop::sample::select(vec![
                "g a", "g", "o b", " g  c ", "usemtl m", "usemtl n", "# x", "", "s 1", "l 1 2", "f 3",
            ])
            .prop_map(String::from),
        ]
    }

    fn line() -> impl Strategy<Value = String> {
        let number = prop_oneof![
            8 => (-64i32..64).prop_map(|i| (i as f32 / 8.0).to_string()),
            1 => prop::sample::select(vec!["1e3", "-0", "nan", "x", ".5", "+2."]).prop_map(String::from),
        ];
        prop_oneof![
            4 => (number.clone(), number.clone(), number.clone()).prop_map(|(a, b, c)| format!("v {a} {b} {c}")),
            1 => (number.clone(), number.clone()).prop_map(|(a, w)| format!("v {a} 1 2 {w}")),
            2 => (number.clone(), number.clone()).prop_map(|(a, b)| format!("vt {a} {b}")),
            2 => (number.clone(), number).prop_map(|(a, b)| format!("vn {a} {b} 1")),
            5 => prop::collection::vec(corner(true), 0..6).prop_map(|c| format!("f {}", c.join(" "))),
            2 => prop::sample::select(vec![
                "g a", "g", "o b", " g  c ", "usemtl m", "usemtl", "# x", "", "s 1", "l 1 2",
                "mtllib none.mtl", "v 1 2 3 0 0 1", "vt 1", "f", "\t",
            ])
            .prop_map(String::from),
        ]
    }

    proptest! {
        /// Whatever the file, a parse this parser accepts equals tobj's (and none panics).
        #[test]
        fn accepted_parses_equal_tobj(
            lines in prop::collection::vec(line(), 0..30),
            with_preamble in any::<bool>(),
            crlf in any::<bool>(),
            trailing_newline in any::<bool>(),
            chunk in 1usize..40,
            block in 1usize..50,
        ) {
            let mut text = if with_preamble { preamble() } else { String::new() };
            text += &lines.join(if crlf { "\r\n" } else { "\n" });
            if trailing_newline {
                text.push('\n');
            }
            compare(Path::new("/nonexistent/p.obj"), text.as_bytes(), &[chunk], &[block]);
        }

        /// Files of well-formed lines take the fast path, and it equals tobj.
        #[test]
        fn well_formed_files_take_the_fast_path(
            lines in prop::collection::vec(clean_line(), 0..40),
            crlf in any::<bool>(),
            chunk in 1usize..60,
            block in 1usize..80,
        ) {
            let text = preamble() + &lines.join(if crlf { "\r\n" } else { "\n" });
            prop_assert!(compare(Path::new("/nonexistent/p.obj"), text.as_bytes(), &[chunk], &[block]));
        }
    }
}
