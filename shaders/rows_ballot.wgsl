
// `shade_rows`' bit phases with subgroup ballots, where the adapter has subgroups and a
// row's workgroup is one subgroup of at most 32 lanes: lane i takes pixels i, i + lanes,
// … of the chunk, so neighbouring lanes load neighbouring texels, and one ballot gives
// `row_lanes` bits of a word at once, which the first lane stores.

// The lane's index in its subgroup (all lanes active).
fn subgroup_lane() -> u32 {
    return subgroupExclusiveAdd(1u);
}

// Where the bits of step `k`'s pixels lie: the word and the shift within it.
fn step_word(k: u32) -> vec2<u32> {
    let first = k * row_lanes;
    return vec2<u32>(first / 32u, first % 32u);
}

fn step_mask(shift: u32) -> u32 {
    return (0xffffffffu >> (32u - min(row_lanes, 32u))) << shift;
}

// Marks chunk `c`: each pixel's id, whether it is covered and whether it starts a run
// (the core's continuation test).
fn mark_chunk(c: u32, p_index: u32, y: u32) {
    let lane = subgroup_lane();
    let w = shade.width;
    let base = c * CHUNK;
    // The id of the pixel before the step's first: loaded for the chunk's first step,
    // then the last lane's of the step before.
    var carried = NO_TRIANGLE;
    if base > 0u && base - 1u < w {
        carried = id_at(base - 1u, y);
    }
    for (var k = 0u; k < CHUNK / row_lanes; k++) {
        let q = k * row_lanes + lane;
        let x = base + q;
        var here = NO_TRIANGLE;
        if x < w {
            here = id_at(x, y);
        }
        // Each pixel's left neighbour from the lane before: one load a pixel.
        var before = subgroupShuffleUp(here, 1u);
        if lane == 0u {
            before = carried;
        }
        carried = subgroupShuffle(here, row_lanes - 1u);
        chunk_ids[(c % KEPT) * CHUNK + q] = here;
        let covered = here != NO_TRIANGLE;
        let starts = covered && (before == NO_TRIANGLE || !continues(x, y, before, here));
        let covered_now = subgroupBallot(covered).x;
        let starts_now = subgroupBallot(starts).x;
        if lane == 0u {
            let at = step_word(k);
            put_run_bits(
                (c % KEPT) * CHUNK_WORDS + at.x,
                step_mask(at.y),
                covered_now << at.y,
                starts_now << at.y,
            );
        }
    }
}

// Places each pixel of chunk `c` in its run (`pixel_state`) and sets the chunk's record
// and head bits.
fn place_chunk(c: u32, p_index: u32) {
    let lane = subgroup_lane();
    let base = c * CHUNK;
    for (var k = 0u; k < CHUNK / row_lanes; k++) {
        let q = k * row_lanes + lane;
        let x = base + q;
        var r: RunPixel;
        r.covered = has_bit(atomicLoad(&covered_bits[(c % KEPT) * CHUNK_WORDS + q / 32u]), q);
        let next = q + 1u;
        r.ends = r.covered && ((break_word(c, next / 32u) >> (next % 32u)) & 1u) != 0u;
        r.run = 0u;
        if r.covered {
            let at = run_start_in_chunk(c, q);
            r.run = select(base + at, open_run[c & 1u], at == NO_PIXEL);
        }
        r.single = r.covered && r.run == x && r.ends;
        r.head = r.covered && !r.ends && ((x - r.run) % poly.interval) == 0u;
        pixel_state[q] = pack_run(r);
        let records = subgroupBallot(r.single || r.head).x;
        let heads = subgroupBallot(r.head).x;
        if lane == 0u {
            let at = step_word(k);
            put_record_bits(at.x, step_mask(at.y), records << at.y, heads << at.y);
        }
    }
}
