//! Reference velocities of a clip: forward differences between frames, then DeepMimic's
//! zero-phase 2nd-order Butterworth low-pass (`cMathUtil::ButterworthFilter`), column by column.

use crate::math::quat_to_rotvec;
use crate::pose::{JointCoord, JointRate, Pose, PoseVel};

/// The velocity that takes pose `a` to pose `b` in `dt_secs`:
/// root linear = Δp/dt (world), root angular = rotvec(q_b · q_a⁻¹)/dt (world),
/// spherical = rotvec(q_a⁻¹ · q_b)/dt (child-local), revolute = Δθ/dt.
pub fn finite_difference(a: &Pose, b: &Pose, dt_secs: f32, out: &mut PoseVel) {
    let inv_dt = 1.0 / dt_secs;
    out.root_lin_m_per_s = (b.root_pos_m - a.root_pos_m) * inv_dt;
    out.root_ang_rad_per_s = quat_to_rotvec(b.root_rot * a.root_rot.conjugate()) * inv_dt;
    out.joints.clear();
    out.joints.extend(
        a.joints
            .iter()
            .zip(&b.joints)
            .map(|(ja, jb)| match (*ja, *jb) {
                (JointCoord::Rotation(qa), JointCoord::Rotation(qb)) => {
                    JointRate::Angular(quat_to_rotvec(qa.conjugate() * qb) * inv_dt)
                }
                (JointCoord::Angle(x), JointCoord::Angle(y)) => JointRate::Angle((y - x) * inv_dt),
                _ => JointRate::None,
            }),
    );
}

/// Zero-phase 2nd-order Butterworth low-pass, run forward then backward over `samples` in
/// place. `dt_secs` is the sampling interval, `cutoff_hz` the −3 dB frequency. The filter state
/// starts at the first sample on the forward pass and at the last sample on the backward pass,
/// so a constant signal passes unchanged.
pub fn butterworth_zero_phase(samples: &mut [f64], dt_secs: f64, cutoff_hz: f64) {
    let (Some(&first), true) = (samples.first(), cutoff_hz > 0.0 && dt_secs > 0.0) else {
        return;
    };
    let sampling_hz = 1.0 / dt_secs;
    // Bilinear-transform coefficients of the 2nd-order Butterworth low-pass.
    let wc = (std::f64::consts::PI * cutoff_hz / sampling_hz).tan();
    let k1 = std::f64::consts::SQRT_2 * wc;
    let k2 = wc * wc;
    let a = k2 / (1.0 + k1 + k2);
    let b = 2.0 * a;
    let c = a;
    let k3 = b / k2;
    let d = -2.0 * a + k3;
    let e = 1.0 - 2.0 * a - k3;

    let coeffs = [a, b, c, d, e];
    biquad_pass(samples.iter_mut(), first, coeffs);
    let last = samples.last().copied().unwrap_or(first);
    biquad_pass(samples.iter_mut().rev(), last, coeffs);
}

/// One pass of `y[s] = a·x[s] + b·x[s−1] + c·x[s−2] + d·y[s−1] + e·y[s−2]` in place, with
/// the history initialised to `init`.
fn biquad_pass<'a>(
    samples: impl Iterator<Item = &'a mut f64>,
    init: f64,
    [a, b, c, d, e]: [f64; 5],
) {
    let (mut x1, mut x2, mut y1, mut y2) = (init, init, init, init);
    for s in samples {
        let x = *s;
        let y = a * x + b * x1 + c * x2 + d * y1 + e * y2;
        *s = y;
        x2 = x1;
        x1 = x;
        y2 = y1;
        y1 = y;
    }
}

/// Per-frame velocities of a clip: forward differences (the last frame copies the one before
/// it), then the filter per column with the sampling interval of frame 0. `cutoff_hz <= 0`
/// disables filtering.
pub fn frame_velocities(frames: &[Pose], frame_dt_secs: &[f64], cutoff_hz: f64) -> Vec<PoseVel> {
    let n = frames.len();
    let template = |p: &Pose| PoseVel {
        root_lin_m_per_s: glam::Vec3::ZERO,
        root_ang_rad_per_s: glam::Vec3::ZERO,
        joints: Vec::with_capacity(p.joints.len()),
    };
    let mut vels: Vec<PoseVel> = Vec::with_capacity(n);
    for i in 0..n.saturating_sub(1) {
        let mut v = template(&frames[i]);
        finite_difference(&frames[i], &frames[i + 1], frame_dt_secs[i] as f32, &mut v);
        vels.push(v);
    }
    match vels.last().cloned() {
        Some(last) => vels.push(last),
        None => {
            if let Some(f) = frames.first() {
                let mut v = template(f);
                finite_difference(f, f, 1.0, &mut v);
                vels.push(v);
            }
        }
    }
    if cutoff_hz > 0.0 && n > 1 {
        let dt0 = frame_dt_secs[0];
        let mut cols = Vec::new();
        vels[0].write_columns(&mut cols);
        let num_cols = cols.len();
        let mut table: Vec<Vec<f64>> = vec![Vec::with_capacity(n); num_cols];
        for v in &vels {
            v.write_columns(&mut cols);
            for (column, &x) in table.iter_mut().zip(&cols) {
                column.push(f64::from(x));
            }
        }
        for column in &mut table {
            butterworth_zero_phase(column, dt0, cutoff_hz);
        }
        for (i, v) in vels.iter_mut().enumerate() {
            cols.clear();
            cols.extend(table.iter().map(|column| column[i] as f32));
            v.read_columns(&cols);
        }
    }
    vels
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constant_signal_passes_unchanged() {
        let mut x = vec![2.5; 40];
        butterworth_zero_phase(&mut x, 1.0 / 30.0, 6.0);
        assert!(x.iter().all(|v| (v - 2.5).abs() < 1e-12));
    }

    #[test]
    fn coefficients_match_a_hand_computation() {
        // 30 Hz sampling, 6 Hz cut-off: wc = tan(π·6/30) = tan(0.2π) = 0.7265425280.
        // k1 = √2·wc = 1.0274863, k2 = wc² = 0.5278640; a = k2/(1+k1+k2) = 0.2065721.
        // One forward step from rest at 0 with input x0 = 1 (state initialised from x0 = 1)
        // is a constant, so instead feed [0, 1]: the state starts at 0, y1 = a·1 = 0.2065720.
        // The backward pass then starts from y1 (state = 0.2065720): z1 = y1, and
        // z0 = a·y0 + b·y1 + c·y1 + d·z1 + e·z1 with y0 = 0, which equals
        // (3a + d + e)·0.2065720 = (3a − 2a + k3 + 1 − 2a − k3)·y1 = (1 − a)·y1.
        let a = 0.206_572_08_f64;
        let mut x = vec![0.0, 1.0];
        butterworth_zero_phase(&mut x, 1.0 / 30.0, 6.0);
        assert!((x[1] - a).abs() < 1e-6, "{x:?}");
        assert!((x[0] - (1.0 - a) * a).abs() < 1e-6, "{x:?}");
    }

    #[test]
    fn attenuates_high_frequencies() {
        // A 15 Hz alternating signal sampled at 30 Hz is far above the 6 Hz cut-off.
        let mut x: Vec<f64> = (0..60)
            .map(|i| if i % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        butterworth_zero_phase(&mut x, 1.0 / 30.0, 6.0);
        let mid = x[20..40].iter().map(|v| v.abs()).fold(0.0, f64::max);
        assert!(mid < 0.05, "max amplitude {mid}");
    }
}
