// The 3D scene: instanced unit meshes (Lambert + hemisphere light + a little specular) and a
// checkered ground plane. Colours are linear; the target is sRGB, so the hardware encodes.

struct Globals {
    view_proj: mat4x4<f32>,
    eye: vec4<f32>,
    // xyz: direction towards the light; w: unused.
    light_dir: vec4<f32>,
    // x: ground tile size (m); y: ground half extent (m); zw: unused.
    ground: vec4<f32>,
};

@group(0) @binding(0) var<uniform> g: Globals;

struct MeshIn {
    @location(0) pos: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) m0: vec4<f32>,
    @location(3) m1: vec4<f32>,
    @location(4) m2: vec4<f32>,
    @location(5) m3: vec4<f32>,
    @location(6) color: vec4<f32>,
};

struct MeshOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec4<f32>,
};

@vertex
fn vs_mesh(v: MeshIn) -> MeshOut {
    let m = mat4x4<f32>(v.m0, v.m1, v.m2, v.m3);
    let world = m * vec4<f32>(v.pos, 1.0);
    // Normals under a rotation R times a scale S transform by R S⁻¹ = (R S) S⁻²: divide by the
    // squared column lengths, then apply the model matrix.
    let s2 = vec3<f32>(dot(v.m0.xyz, v.m0.xyz), dot(v.m1.xyz, v.m1.xyz), dot(v.m2.xyz, v.m2.xyz));
    let n = (m * vec4<f32>(v.normal / max(s2, vec3<f32>(1e-12)), 0.0)).xyz;
    var out: MeshOut;
    out.clip = g.view_proj * world;
    out.world = world.xyz;
    out.normal = normalize(n);
    out.color = v.color;
    return out;
}

fn shade(base: vec3<f32>, n: vec3<f32>, world: vec3<f32>) -> vec3<f32> {
    let l = normalize(g.light_dir.xyz);
    let diffuse = max(dot(n, l), 0.0);
    let hemi = 0.5 + 0.5 * n.y;
    let v = normalize(g.eye.xyz - world);
    let h = normalize(l + v);
    let spec = pow(max(dot(n, h), 0.0), 32.0) * 0.15;
    return base * (0.25 + 0.2 * hemi + 0.65 * diffuse) + vec3<f32>(spec);
}

@fragment
fn fs_mesh(in: MeshOut) -> @location(0) vec4<f32> {
    return vec4<f32>(shade(in.color.rgb, normalize(in.normal), in.world), in.color.a);
}

struct GroundOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
};

// Two triangles covering a square of half extent g.ground.y centred under the eye.
@vertex
fn vs_ground(@builtin(vertex_index) i: u32) -> GroundOut {
    var corners = array<vec2<f32>, 6>(
        vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, 1.0), vec2<f32>(1.0, -1.0),
        vec2<f32>(-1.0, -1.0), vec2<f32>(-1.0, 1.0), vec2<f32>(1.0, 1.0),
    );
    let c = corners[i] * g.ground.y + vec2<f32>(g.eye.x, g.eye.z);
    let world = vec3<f32>(c.x, 0.0, c.y);
    var out: GroundOut;
    out.clip = g.view_proj * vec4<f32>(world, 1.0);
    out.world = world;
    return out;
}

@fragment
fn fs_ground(in: GroundOut) -> @location(0) vec4<f32> {
    let tile = g.ground.x;
    let cell = floor(in.world.xz / tile);
    let checker = (i32(cell.x) + i32(cell.y)) & 1;
    var base = select(vec3<f32>(0.55, 0.57, 0.6), vec3<f32>(0.45, 0.47, 0.5), checker == 1);
    // Thin lines every tile, darker every 5 tiles.
    let f = abs(fract(in.world.xz / tile + 0.5) - 0.5) * tile;
    let line = min(f.x, f.y);
    if (line < 0.01) {
        base = base * 0.75;
    }
    let dist = length(in.world.xz - g.eye.xz);
    let fade = clamp(dist / g.ground.y, 0.0, 1.0);
    let sky = vec3<f32>(0.75, 0.82, 0.9);
    let lit = shade(base, vec3<f32>(0.0, 1.0, 0.0), in.world);
    return vec4<f32>(mix(lit, sky, fade * fade), 1.0);
}
