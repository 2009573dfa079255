
// `shade_rows`' bit phases without subgroup operations: each lane takes a segment of
// the chunk (`mark_segment`, `place_segment`).

fn mark_chunk(c: u32, p: u32, y: u32) {
    mark_segment(c, p, y);
}

fn place_chunk(c: u32, p: u32) {
    place_segment(c, p);
}
