//! Why an episode ends: a pure decision from what the step observed.

/// The end state of an episode after a control step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Done {
    /// Still going.
    #[default]
    Running,
    /// A failure: a fall (a fall-contact body touched the ground, or the root left the
    /// ground's bounds), or the pose strayed too far from the reference (when pose
    /// termination is on). Terminal: the value after it is 0.
    Fail,
    /// The time limit was reached: a truncation, bootstrapped from the critic.
    TimeLimit,
    /// A clip that does not loop was played to its end (and held). Terminal. DeepMimic v2018
    /// marks this case Fail; both bootstrap a value of 0.
    Success,
    /// The simulation exploded (a non-finite number or a body faster than the limit): the
    /// episode is discarded and counted, as DeepMimic's `CheckValidEpisode`.
    Invalid,
}

impl Done {
    /// True for every end except [`Done::Running`].
    pub fn is_done(self) -> bool {
        self != Self::Running
    }

    /// True when the episode ends with a terminal state (no bootstrapping).
    pub fn is_terminal(self) -> bool {
        matches!(self, Self::Fail | Self::Success)
    }

    /// A short lowercase name, for logs and metrics.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Running => "running",
            Self::Fail => "fail",
            Self::TimeLimit => "time_limit",
            Self::Success => "success",
            Self::Invalid => "invalid",
        }
    }
}

/// What a control step observed, for [`check`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepObservation {
    /// A fall-contact body touched the ground during the step.
    pub fall_contact: bool,
    /// A body strayed beyond the pose-termination distance from the reference.
    pub pose_too_far: bool,
    /// The root left the ground's x/z bounds.
    pub out_of_bounds: bool,
    /// The root's rotation is more than π/2 from the reference's, with `root_rot_fail` on.
    pub root_rot_off: bool,
    /// Every state number is finite and no body is faster than the limit.
    pub valid: bool,
    /// Episode time after the step (s).
    pub elapsed_secs: f64,
    /// The episode's time limit (s).
    pub time_limit_secs: f64,
    /// A non-looping clip has been played past its end and hold time.
    pub clip_finished: bool,
}

/// Time slack when comparing against the time limit (s): control steps add up 1/30 s in
/// floating point.
pub const TIME_EPS_SECS: f64 = 1e-9;

/// The episode's state after a step. Priority: invalid, fail, success, time limit.
pub fn check(o: &StepObservation) -> Done {
    if !o.valid {
        Done::Invalid
    } else if o.fall_contact || o.out_of_bounds || o.pose_too_far || o.root_rot_off {
        Done::Fail
    } else if o.clip_finished {
        Done::Success
    } else if o.elapsed_secs + TIME_EPS_SECS >= o.time_limit_secs {
        Done::TimeLimit
    } else {
        Done::Running
    }
}

/// The episode failed only because a body strayed beyond the pose-termination distance: a
/// [`Done::Fail`] with no fall contact and the root inside the ground's bounds.
pub fn ended_by_pose_limit(o: &StepObservation) -> bool {
    check(o) == Done::Fail
        && o.pose_too_far
        && !o.fall_contact
        && !o.out_of_bounds
        && !o.root_rot_off
}

/// The largest root-rotation difference (rad) that `root_rot_fail` allows (DeepMimic's
/// `cSceneImitate::CheckRootRotFail`: π/2).
pub const ROOT_ROT_FAIL_RAD: f32 = std::f32::consts::FRAC_PI_2;

/// Whether the rotations `a` and `b` (unit quaternions) differ by more than
/// [`ROOT_ROT_FAIL_RAD`]: the angle of `a⁻¹·b` is `2·acos(|a·b|)`, so the test is
/// `|a·b| < cos(π/4)`.
pub fn root_rot_too_far(a: glam::Quat, b: glam::Quat) -> bool {
    a.dot(b).abs() < (0.5 * ROOT_ROT_FAIL_RAD).cos()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn base() -> StepObservation {
        StepObservation {
            fall_contact: false,
            pose_too_far: false,
            out_of_bounds: false,
            root_rot_off: false,
            valid: true,
            elapsed_secs: 1.0,
            time_limit_secs: 20.0,
            clip_finished: false,
        }
    }

    #[test]
    fn priorities() {
        assert_eq!(check(&base()), Done::Running);
        // 600 steps of 1/30 s sum to 20 s only up to rounding: still a time limit.
        let t: f64 = (0..600).map(|_| 1.0 / 30.0).sum();
        assert_eq!(
            check(&StepObservation {
                elapsed_secs: t,
                ..base()
            }),
            Done::TimeLimit
        );
        let fall = StepObservation {
            fall_contact: true,
            elapsed_secs: 20.0,
            ..base()
        };
        assert_eq!(check(&fall), Done::Fail);
        assert_eq!(
            check(&StepObservation {
                valid: false,
                ..fall
            }),
            Done::Invalid
        );
        assert_eq!(
            check(&StepObservation {
                clip_finished: true,
                ..base()
            }),
            Done::Success
        );
        assert_eq!(
            check(&StepObservation {
                root_rot_off: true,
                ..base()
            }),
            Done::Fail
        );
        assert!(Done::Fail.is_terminal() && !Done::TimeLimit.is_terminal());
    }

    #[test]
    fn root_rotation_fail_is_beyond_a_quarter_turn() {
        use glam::{Quat, Vec3};
        let r = Quat::from_axis_angle(Vec3::new(0.3, 1.0, -0.2).normalize_or_zero(), 0.7);
        // Turned by 89 and 91 degrees about any axis, from any start.
        for axis in [
            Vec3::X,
            Vec3::Y,
            Vec3::new(1.0, 1.0, 0.0).normalize_or_zero(),
        ] {
            let near = r * Quat::from_axis_angle(axis, 89f32.to_radians());
            let far = r * Quat::from_axis_angle(axis, 91f32.to_radians());
            assert!(!root_rot_too_far(r, near), "{axis}");
            assert!(root_rot_too_far(r, far), "{axis}");
            // q and -q are the same rotation.
            assert!(root_rot_too_far(r, -far) && !root_rot_too_far(r, -near));
        }
        // A half turn is far; no turn is not.
        assert!(root_rot_too_far(Quat::IDENTITY, Quat::from_rotation_y(3.1)));
        assert!(!root_rot_too_far(r, r));
    }

    #[test]
    fn a_pose_limit_end_is_one_nothing_else_caused() {
        let far = StepObservation {
            pose_too_far: true,
            ..base()
        };
        assert_eq!(check(&far), Done::Fail);
        assert!(ended_by_pose_limit(&far));
        // A finished non-looping clip strays too: the fail outranks the success.
        assert!(ended_by_pose_limit(&StepObservation {
            clip_finished: true,
            ..far
        }));
        // A fall, leaving the ground or an explosion in the same step is that, not the limit.
        for other in [
            StepObservation {
                fall_contact: true,
                ..far
            },
            StepObservation {
                out_of_bounds: true,
                ..far
            },
            StepObservation {
                valid: false,
                ..far
            },
            StepObservation {
                root_rot_off: true,
                ..far
            },
        ] {
            assert!(!ended_by_pose_limit(&other), "{other:?}");
        }
        assert!(!ended_by_pose_limit(&base()));
        assert!(!ended_by_pose_limit(&StepObservation {
            fall_contact: true,
            ..base()
        }));
    }
}
