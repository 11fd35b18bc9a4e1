//! Flight: when a character is off the ground, and how high its root goes. One rule for a
//! clip played kinematically and for a simulated character, so that the two can be compared
//! (the study's jump-hop character "never left the ground"; this is how that is measured).
//!
//! A character is airborne while the lowest point of every body's shape is more than
//! [`AIRBORNE_CLEARANCE_M`] above the ground (y = 0). *Flight* is stricter: the lowest point
//! more than [`FLIGHT_CLEARANCE_M`] up, counted only in unbroken spans of at least
//! [`FLIGHT_MIN_SPAN_SECS`], so that a stumble or a foot grazing the ground does not count as
//! a hop. The peak root height is measured above the standing root height: the root joint's
//! height in the rest pose with the lowest point on the ground.

use crate::character::Character;
use crate::clip::MotionClip;
use crate::error::Result;
use crate::kinematics::Kinematics;
use crate::math::Transform;
use crate::pose::Pose;

/// Gravity (m/s²), DeepMimic's value: the simulation's, and the one by which a clip's flight
/// is judged ballistic ([`crate::mocap::hop_repair`]).
pub const GRAVITY_M_PER_S2: f32 = 9.8;

/// Clearance (m) above which a character counts as airborne: 2 cm, above the few millimetres
/// by which resting simulated feet or retargeted clip feet sit off the ground, and below the
/// height a foot clears in a hop.
pub const AIRBORNE_CLEARANCE_M: f32 = 0.02;

/// Clearance (m) above which a character is in flight ([`Flight::flight_secs_per_cycle`]).
pub const FLIGHT_CLEARANCE_M: f32 = 0.03;

/// The shortest unbroken span (s) of samples above [`FLIGHT_CLEARANCE_M`] that counts as
/// flight.
pub const FLIGHT_MIN_SPAN_SECS: f64 = 0.1;

/// Sampling rate (Hz) of [`clip_flight`]: DeepMimic's 30 Hz control rate, the rate at which
/// the simulated character is observed.
pub const FLIGHT_SAMPLE_HZ: f64 = 30.0;

/// Flight statistics over some stretch of motion.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Flight {
    /// Time airborne per cycle of the clip (s): airborne time × clip duration / time observed.
    pub airborne_secs_per_cycle: f64,
    /// Fraction of the observed time airborne.
    pub airborne_fraction: f64,
    /// Time in flight per cycle of the clip (s): the samples in unbroken spans of at least
    /// [`FLIGHT_MIN_SPAN_SECS`] above [`FLIGHT_CLEARANCE_M`], × clip duration / time observed.
    pub flight_secs_per_cycle: f64,
    /// The highest root height above standing (m).
    pub peak_root_height_m: f64,
}

/// The root joint's height (m) when the character stands in its rest pose with its lowest
/// point on the ground.
pub fn standing_root_height_m(character: &Character) -> f32 {
    let mut k = Kinematics::new(character);
    k.compute(character, &Pose::rest(character));
    -k.lowest_y(character, 0..character.num_joints())
}

/// The lowest point (m) of `character`'s shapes placed at `world_from_body` (one per body).
pub fn lowest_point_m(character: &Character, world_from_body: &[Transform]) -> f32 {
    character
        .bodies
        .iter()
        .zip(world_from_body)
        .map(|(b, t)| b.lowest_y(t))
        .fold(f32::INFINITY, f32::min)
}

/// What a [`FlightMeter`] has counted: what adds up over meters (one per episode, or per
/// rank).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FlightCounts {
    /// Samples.
    pub samples: u64,
    /// Of those, airborne ([`AIRBORNE_CLEARANCE_M`]).
    pub airborne: u64,
    /// Of those, in flight: in unbroken spans of at least [`FLIGHT_MIN_SPAN_SECS`] above
    /// [`FLIGHT_CLEARANCE_M`] (a span still open at the last sample counts when it is long
    /// enough already).
    pub flight: u64,
}

impl std::ops::AddAssign for FlightCounts {
    fn add_assign(&mut self, other: Self) {
        self.samples += other.samples;
        self.airborne += other.airborne;
        self.flight += other.flight;
    }
}

/// Accumulates [`Flight`] from one stream of samples at a fixed rate (one episode: the
/// flight spans run from one sample to the next).
#[derive(Clone, Debug)]
pub struct FlightMeter {
    standing_root_m: f32,
    dt_secs: f64,
    counts: FlightCounts,
    /// Samples in the current unbroken span above [`FLIGHT_CLEARANCE_M`].
    span: u64,
    peak_root_m: f32,
}

impl FlightMeter {
    /// A meter for `character` sampled every `dt_secs`.
    pub fn new(character: &Character, dt_secs: f64) -> Self {
        Self {
            standing_root_m: standing_root_height_m(character),
            dt_secs,
            counts: FlightCounts::default(),
            span: 0,
            peak_root_m: f32::NEG_INFINITY,
        }
    }

    /// The fewest samples of `dt_secs` that make a span of [`FLIGHT_MIN_SPAN_SECS`] (3 at
    /// 30 Hz).
    fn min_span_samples(&self) -> u64 {
        ((FLIGHT_MIN_SPAN_SECS / self.dt_secs - 1e-9).ceil() as u64).max(1)
    }

    /// One sample: the character's lowest point and root joint height (m).
    pub fn add(&mut self, lowest_point_m: f32, root_height_m: f32) {
        self.counts.samples += 1;
        if lowest_point_m > AIRBORNE_CLEARANCE_M {
            self.counts.airborne += 1;
        }
        if lowest_point_m > FLIGHT_CLEARANCE_M {
            self.span += 1;
        } else {
            self.close_span();
        }
        self.peak_root_m = self.peak_root_m.max(root_height_m);
    }

    /// Ends the current span above [`FLIGHT_CLEARANCE_M`], counting it when long enough.
    fn close_span(&mut self) {
        if self.span >= self.min_span_samples() {
            self.counts.flight += self.span;
        }
        self.span = 0;
    }

    /// What the meter has counted (a span still open counts when it is long enough).
    pub fn counts(&self) -> FlightCounts {
        let open = if self.span >= self.min_span_samples() {
            self.span
        } else {
            0
        };
        FlightCounts {
            flight: self.counts.flight + open,
            ..self.counts
        }
    }

    /// Adds the counts of another meter ([`FlightMeter::counts`]), for a measurement made
    /// in parts; the peak is not carried. The current span is closed first, so spans do not
    /// join across parts.
    pub fn add_counts(&mut self, other: FlightCounts) {
        self.close_span();
        self.counts += other;
    }

    /// The statistics, with cycles of `cycle_secs`; all zero before the first sample.
    pub fn flight(&self, cycle_secs: f64) -> Flight {
        let counts = self.counts();
        if counts.samples == 0 {
            return Flight::default();
        }
        let per_cycle =
            |n: u64| n as f64 * self.dt_secs * cycle_secs / (counts.samples as f64 * self.dt_secs);
        Flight {
            airborne_secs_per_cycle: per_cycle(counts.airborne),
            airborne_fraction: counts.airborne as f64 / counts.samples as f64,
            flight_secs_per_cycle: per_cycle(counts.flight),
            peak_root_height_m: f64::from(self.peak_root_m - self.standing_root_m),
        }
    }
}

/// The clip's own flight over one cycle, sampled at [`FLIGHT_SAMPLE_HZ`].
pub fn clip_flight(character: &Character, clip: &MotionClip) -> Result<Flight> {
    let track = clip_flight_track(character, clip)?;
    let mut meter = FlightMeter::new(character, 1.0 / FLIGHT_SAMPLE_HZ);
    for s in &track {
        meter.add(s.lowest_point_m, s.root_height_m);
    }
    Ok(meter.flight(clip.duration_secs()))
}

/// One sample of [`clip_flight_track`].
#[derive(Clone, Debug, PartialEq)]
pub struct FlightSample {
    /// Clip time (s).
    pub time_secs: f64,
    /// Root joint height (m).
    pub root_height_m: f32,
    /// Whole-body centre-of-mass height (m).
    pub com_height_m: f32,
    /// The lowest point of every body's shape (m).
    pub lowest_point_m: f32,
    /// The body that holds the lowest point.
    pub lowest_body: usize,
    /// Whether the sample counts as airborne ([`AIRBORNE_CLEARANCE_M`]).
    pub airborne: bool,
}

/// The clip's root, centre-of-mass and lowest-point heights over one cycle, sampled at
/// [`FLIGHT_SAMPLE_HZ`]: what `trainer inspect-motion --frames` prints.
pub fn clip_flight_track(character: &Character, clip: &MotionClip) -> Result<Vec<FlightSample>> {
    clip.check_layout(character)?;
    let dt_secs = 1.0 / FLIGHT_SAMPLE_HZ;
    let n = ((clip.duration_secs() * FLIGHT_SAMPLE_HZ).round() as usize).max(1);
    let mut k = Kinematics::new(character);
    let mut pose = Pose::rest(character);
    let mut track = Vec::with_capacity(n);
    for i in 0..n {
        let time_secs = i as f64 * dt_secs;
        clip.sample_pose_into(time_secs, &mut pose);
        k.compute(character, &pose);
        let (lowest_body, lowest_point_m) = character
            .bodies
            .iter()
            .zip(&k.world_from_body)
            .map(|(b, t)| b.lowest_y(t))
            .enumerate()
            .fold(
                (0, f32::INFINITY),
                |best, (j, y)| if y < best.1 { (j, y) } else { best },
            );
        track.push(FlightSample {
            time_secs,
            root_height_m: pose.root_pos_m.y,
            com_height_m: k.com_m(character).y,
            lowest_point_m,
            lowest_body,
            airborne: lowest_point_m > AIRBORNE_CLEARANCE_M,
        });
    }
    Ok(track)
}
