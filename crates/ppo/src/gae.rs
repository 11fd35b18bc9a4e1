//! Generalised advantage estimation (equivalently TD(λ) returns) over a rollout of `T` steps
//! of `N` environments, stored step-major (`t · N + i`). Pure functions on slices.

/// How a step ended, for bootstrapping.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum StepEnd {
    /// The episode goes on: bootstrap from the next step's value.
    #[default]
    Continue,
    /// A terminal state (fall, finished clip): the value after it is 0.
    Terminal,
    /// A time limit: bootstrap from the critic's value of the final observation.
    Truncated,
    /// A discarded episode (simulation exploded): cut here; the trainer masks its samples.
    Discard,
}

/// Fills `adv` and `ret` (both `T · N`). `values[t·N+i]` = V(s_t); `final_values[t·N+i]` =
/// V(final observation) where the step was [`StepEnd::Truncated`]; `last_values[i]` =
/// V(s_T) after the rollout.
///
/// `δ_t = r_t + γ·V_next − V(s_t)`, `A_t = δ_t + γλ·A_{t+1}` while the episode continues;
/// `V_next` is V(s_{t+1}), 0 after a terminal step, the final observation's value after a
/// truncation. Returns are `A + V`.
#[allow(
    clippy::too_many_arguments,
    reason = "slices of one rollout, named at the call site"
)]
pub fn compute(
    rewards: &[f32],
    values: &[f32],
    ends: &[StepEnd],
    final_values: &[f32],
    last_values: &[f32],
    gamma: f32,
    lambda: f32,
    adv: &mut [f32],
    ret: &mut [f32],
) {
    let n = last_values.len();
    let t_len = rewards.len() / n.max(1);
    for (i, &last) in last_values.iter().enumerate() {
        let mut next_adv = 0.0;
        let mut next_value = last;
        for t in (0..t_len).rev() {
            let k = t * n + i;
            let (v_next, cont) = match ends[k] {
                StepEnd::Continue => (next_value, 1.0),
                StepEnd::Terminal | StepEnd::Discard => (0.0, 0.0),
                StepEnd::Truncated => (final_values[k], 0.0),
            };
            let delta = rewards[k] + gamma * v_next - values[k];
            let a = delta + gamma * lambda * cont * next_adv;
            adv[k] = a;
            ret[k] = a + values[k];
            next_adv = a;
            next_value = values[k];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_worked_single_env() {
        // γ = 0.5, λ = 0.5, one env, 3 steps, rewards 1, 1, 1, values 2, 2, 2, last value 4.
        // All continue: δ = 1 + 0.5·2 − 2 = 0 for t = 0, 1; δ_2 = 1 + 0.5·4 − 2 = 1.
        // A_2 = 1, A_1 = 0 + 0.25·1 = 0.25, A_0 = 0 + 0.25·0.25 = 0.0625.
        let mut adv = [0.0; 3];
        let mut ret = [0.0; 3];
        let ends = [StepEnd::Continue; 3];
        compute(
            &[1.0; 3],
            &[2.0; 3],
            &ends,
            &[0.0; 3],
            &[4.0],
            0.5,
            0.5,
            &mut adv,
            &mut ret,
        );
        assert_eq!(adv, [0.0625, 0.25, 1.0]);
        assert_eq!(ret, [2.0625, 2.25, 3.0]);
    }

    #[test]
    fn terminal_bootstraps_zero_truncation_bootstraps_the_critic() {
        // Step 1 ends: as a fall, δ_1 = 1 + 0 − 2 = −1; as a time limit with V(final) = 6,
        // δ_1 = 1 + 0.5·6 − 2 = 2. Either way step 0 does not see past step 1's end:
        // A_0 = (1 + 0.5·2 − 2) + 0.25·A_1 = 0.25·A_1.
        for (end, a1) in [(StepEnd::Terminal, -1.0), (StepEnd::Truncated, 2.0)] {
            let mut adv = [0.0; 3];
            let mut ret = [0.0; 3];
            let ends = [StepEnd::Continue, end, StepEnd::Continue];
            let finals = [0.0, 6.0, 0.0];
            compute(
                &[1.0; 3],
                &[2.0; 3],
                &ends,
                &finals,
                &[4.0],
                0.5,
                0.5,
                &mut adv,
                &mut ret,
            );
            assert_eq!(adv[1], a1, "{end:?}");
            assert_eq!(adv[0], 0.25 * a1, "{end:?}");
            // Step 2 starts a new episode and bootstraps from the last value: A_2 = 1.
            assert_eq!(adv[2], 1.0);
        }
    }

    #[test]
    fn envs_are_independent() {
        // Two envs interleaved step-major; env 1 falls at t = 0.
        let mut adv = [0.0; 4];
        let mut ret = [0.0; 4];
        let ends = [
            StepEnd::Continue,
            StepEnd::Terminal,
            StepEnd::Continue,
            StepEnd::Continue,
        ];
        compute(
            &[1.0; 4],
            &[0.0; 4],
            &ends,
            &[0.0; 4],
            &[0.0, 0.0],
            0.5,
            1.0,
            &mut adv,
            &mut ret,
        );
        // env 0: A_1 = 1, A_0 = 1 + 0.5·1 = 1.5. env 1: A_0 = 1 (terminal), A_1 = 1.
        assert_eq!(adv, [1.5, 1.0, 1.0, 1.0]);
    }
}
