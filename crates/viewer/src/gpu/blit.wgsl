// Blit of the resolved scene into egui's pass: a full-screen triangle over the callback's
// viewport. `gamma.x` = 1 encodes linear → sRGB by hand for non-sRGB targets.
struct BlitOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) uv: vec2<f32>,
};

@group(0) @binding(0) var scene_tex: texture_2d<f32>;
@group(0) @binding(1) var scene_sampler: sampler;
@group(0) @binding(2) var<uniform> gamma: vec4<f32>;

@vertex
fn vs_blit(@builtin(vertex_index) i: u32) -> BlitOut {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    var out: BlitOut;
    out.clip = vec4<f32>(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0, 0.0, 1.0);
    out.uv = uv;
    return out;
}

@fragment
fn fs_blit(in: BlitOut) -> @location(0) vec4<f32> {
    let c = textureSample(scene_tex, scene_sampler, in.uv);
    if (gamma.x > 0.5) {
        return vec4<f32>(pow(c.rgb, vec3<f32>(1.0 / 2.2)), c.a);
    }
    return c;
}
