// pointpath.normals — vertex map (deprojection) and per-pixel surface normal.
//
// Inputs:  @group(0) @binding(0) params: NormalsParams (uniform)
//          @group(0) @binding(1) depth: array<f32>           (read)  — depth in mm, 0 = invalid
// Outputs: @group(0) @binding(2) vertices: array<vec4<f32>>  (write) — (x, y, z, 1) metres in the
//                                optical camera frame; (0, 0, 0, 0) where depth is invalid
//          @group(0) @binding(3) normals: array<vec4<f32>>   (write) — (nx, ny, nz, 1), unit,
//                                facing the camera; (0, 0, 0, 0) where no normal can be formed
// Tangents: central differences; where a neighbour is invalid or more than jump·z away in depth,
// the one-sided difference to the other neighbour; none on an axis → no normal. So no normal
// straddles an object edge. Dispatch: 2D, workgroups of 16×4 invocations, each covering 4×1
// pixels. CPU reference: src/cpu/normals.rs (one pixel per call, same arithmetic).
// Neighbour coordinates are clamped before every load, so the module runs without bounds checks.

struct NormalsParams {
    width: u32,
    height: u32,
    fx: f32,
    fy: f32,
    cx: f32,
    cy: f32,
    jump: f32,
    _pad0: f32,
}

@group(0) @binding(0) var<uniform> params: NormalsParams;
@group(0) @binding(1) var<storage, read> depth: array<f32>;
@group(0) @binding(2) var<storage, read_write> vertices: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> normals: array<vec4<f32>>;

// Vertex of pixel (x, y) if it is inside the image and valid; w = 0 otherwise.
fn vertex(x: i32, y: i32) -> vec4<f32> {
    let w = i32(params.width);
    let h = i32(params.height);
    let d = depth[clamp(y, 0, h - 1) * w + clamp(x, 0, w - 1)];
    let ok = x >= 0 && x < w && y >= 0 && y < h && d > 0.0;
    let z = d * 0.001;
    let v = vec4<f32>((f32(x) - params.cx) * z / params.fx, (f32(y) - params.cy) * z / params.fy, z, 1.0);
    return select(vec4<f32>(0.0), v, ok);
}

// Tangent along one axis from the neighbours a (minus side) and b (plus side) of centre c.
fn tangent(a: vec4<f32>, c: vec4<f32>, b: vec4<f32>) -> vec4<f32> {
    let lim = params.jump * c.z;
    let oka = a.w > 0.0 && abs(a.z - c.z) < lim;
    let okb = b.w > 0.0 && abs(b.z - c.z) < lim;
    if (oka && okb) {
        return vec4<f32>(b.xyz - a.xyz, 1.0);
    }
    if (okb) {
        return vec4<f32>(b.xyz - c.xyz, 1.0);
    }
    if (oka) {
        return vec4<f32>(c.xyz - a.xyz, 1.0);
    }
    return vec4<f32>(0.0);
}

// Normal of centre c from its four neighbours (left, right, up, down).
fn normal_of(c: vec4<f32>, l: vec4<f32>, r: vec4<f32>, u: vec4<f32>, d: vec4<f32>) -> vec4<f32> {
    var n = vec4<f32>(0.0);
    if (c.w > 0.0) {
        let tx = tangent(l, c, r);
        let ty = tangent(u, c, d);
        if (tx.w > 0.0 && ty.w > 0.0) {
            var m = cross(tx.xyz, ty.xyz);
            if (dot(m, c.xyz) > 0.0) {
                m = -m;
            }
            let len2 = dot(m, m);
            if (len2 > 1e-20) {
                n = vec4<f32>(m * inverseSqrt(len2), 1.0);
            }
        }
    }
    return n;
}

// Each invocation handles STRIP adjacent pixels of a row, computing each vertex of the 3-row
// window once.
const STRIP: i32 = 4;

@compute @workgroup_size(16, 4, 1)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let w = i32(params.width);
    let h = i32(params.height);
    let x0 = i32(gid.x) * STRIP;
    let y = i32(gid.y);
    if (x0 >= w || y >= h) {
        return;
    }
    var up: array<vec4<f32>, 6>;
    var mid: array<vec4<f32>, 6>;
    var dn: array<vec4<f32>, 6>;
    for (var j = 0; j < STRIP + 2; j = j + 1) {
        up[j] = vertex(x0 - 1 + j, y - 1);
        mid[j] = vertex(x0 - 1 + j, y);
        dn[j] = vertex(x0 - 1 + j, y + 1);
    }
    for (var k = 0; k < STRIP; k = k + 1) {
        let x = x0 + k;
        if (x < w) {
            let i = y * w + x;
            vertices[i] = mid[k + 1];
            normals[i] = normal_of(mid[k + 1], mid[k], mid[k + 2], up[k + 1], dn[k + 1]);
        }
    }
}
