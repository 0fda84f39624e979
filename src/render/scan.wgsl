// Exclusive prefix sum of any length, in levels: `scan_blocks` scans each block of 256 in
// place and writes the block's total to the next level, which is scanned the same way until
// one block holds everything; `add_block_offsets` then adds each level's scanned totals back
// down into the level below.

struct GpuScanLevel {
    count: u32,
    // Uniform structs are padded to 16 bytes.
    _padding0: u32,
    _padding1: u32,
    _padding2: u32,
}

const SCAN_BLOCK: u32 = #{SCAN_BLOCK}u;

@group(0) @binding(0) var<uniform> level: GpuScanLevel;
@group(0) @binding(1) var<storage, read_write> data: array<u32>;
@group(0) @binding(2) var<storage, read_write> block_sums: array<u32>;

var<workgroup> partial: array<u32, SCAN_BLOCK>;

@compute @workgroup_size(SCAN_BLOCK)
fn scan_blocks(
    @builtin(global_invocation_id) id: vec3<u32>,
    @builtin(local_invocation_index) lane: u32,
    @builtin(workgroup_id) block: vec3<u32>,
) {
    var value = 0u;
    if id.x < level.count {
        value = data[id.x];
    }
    partial[lane] = value;
    workgroupBarrier();
    // Hillis-Steele inclusive scan in workgroup memory.
    for (var stride = 1u; stride < SCAN_BLOCK; stride <<= 1u) {
        var left = 0u;
        if lane >= stride {
            left = partial[lane - stride];
        }
        workgroupBarrier();
        partial[lane] += left;
        workgroupBarrier();
    }
    if id.x < level.count {
        data[id.x] = partial[lane] - value;
    }
    if lane == SCAN_BLOCK - 1u {
        block_sums[block.x] = partial[lane];
    }
}

@compute @workgroup_size(SCAN_BLOCK)
fn add_block_offsets(
    @builtin(global_invocation_id) id: vec3<u32>,
    @builtin(workgroup_id) block: vec3<u32>,
) {
    if id.x < level.count {
        data[id.x] += block_sums[block.x];
    }
}
