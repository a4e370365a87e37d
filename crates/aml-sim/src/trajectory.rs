//! Synchronised trapezoidal motion profiles, sampled at the control tick.
//!
//! A move of several joints is planned as one path parameter `s` going from 0 to 1 with a
//! trapezoidal (or triangular) velocity profile; joint `i` is at `start_i + delta_i * s(t)`.
//! The profile's limits on `s` are the tightest of each joint's limits divided by its
//! distance, so every joint stays within its speed, acceleration and deceleration, and all
//! start and arrive together. A move can be told to stop early ([`Profile::stop_from`], for a
//! monitor trip or an interrupt): from that instant it decelerates at the joints' stopping
//! limit ([`JointMove::stop_decel`], their maximum), whatever deceleration the move was
//! programmed with.
//!
//! Units are whatever the caller uses consistently (the simulator uses SI: m or rad, s).

/// One joint's part of a move.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointMove {
    /// Position at the start.
    pub start: f64,
    /// Position at the end.
    pub target: f64,
    /// Top speed (> 0).
    pub max_speed: f64,
    /// Acceleration (> 0).
    pub max_accel: f64,
    /// Deceleration (> 0).
    pub max_decel: f64,
    /// Deceleration of a stop (a monitor trip, an interrupt): the joint's maximum (> 0).
    pub stop_decel: f64,
}

/// The planned motion of a path parameter from 0 to `length` (1 for a whole move).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Segments {
    /// Time spent accelerating from `v0`.
    t_accel: f64,
    /// Time at cruise speed.
    t_cruise: f64,
    /// Time decelerating to rest.
    t_decel: f64,
    /// Speed at the start of the acceleration phase.
    v0: f64,
    /// Cruise (peak) speed.
    v_peak: f64,
    accel: f64,
    decel: f64,
    /// Path parameter at the start of these segments.
    s0: f64,
}

impl Segments {
    fn duration(&self) -> f64 {
        self.t_accel + self.t_cruise + self.t_decel
    }

    /// (position, velocity) at `t` seconds after the segments begin.
    fn sample(&self, t: f64) -> (f64, f64) {
        let t = t.max(0.0);
        if t < self.t_accel {
            let v = self.v0 + self.accel * t;
            return (self.s0 + self.v0 * t + 0.5 * self.accel * t * t, v);
        }
        let s_accel = self.s0 + self.v0 * self.t_accel + 0.5 * self.accel * self.t_accel * self.t_accel;
        let t = t - self.t_accel;
        if t < self.t_cruise {
            return (s_accel + self.v_peak * t, self.v_peak);
        }
        let s_cruise = s_accel + self.v_peak * self.t_cruise;
        let t = (t - self.t_cruise).min(self.t_decel);
        let v = (self.v_peak - self.decel * t).max(0.0);
        (s_cruise + self.v_peak * t - 0.5 * self.decel * t * t, v)
    }
}

/// A planned move: the joints' starts and deltas, and the timing of the path parameter.
#[derive(Clone, Debug, PartialEq)]
pub struct Profile {
    starts: Vec<f64>,
    deltas: Vec<f64>,
    /// Limits of the path parameter (per second, per second²).
    speed: f64,
    decel: f64,
    /// The path parameter's deceleration when stopping early (per second²).
    stop_decel: f64,
    main: Segments,
    /// Set by [`Profile::stop_from`]: the time the stop began and the deceleration after it.
    stop: Option<(f64, Segments)>,
}

/// Plans the fastest trapezoid over `length` starting at rest with `speed`, `accel` and
/// `decel` limits.
fn plan(length: f64, speed: f64, accel: f64, decel: f64) -> Segments {
    if length <= 0.0 {
        return Segments { t_accel: 0.0, t_cruise: 0.0, t_decel: 0.0, v0: 0.0, v_peak: 0.0, accel, decel, s0: 0.0 };
    }
    // Distance needed to reach `speed` and stop again.
    let ramps = speed * speed / (2.0 * accel) + speed * speed / (2.0 * decel);
    let (v_peak, t_cruise) = if ramps <= length {
        (speed, (length - ramps) / speed)
    } else {
        // Triangular: the peak speed that uses the whole length for the two ramps.
        ((2.0 * length * accel * decel / (accel + decel)).sqrt(), 0.0)
    };
    Segments { t_accel: v_peak / accel, t_cruise, t_decel: v_peak / decel, v0: 0.0, v_peak, accel, decel, s0: 0.0 }
}

impl Profile {
    /// Plans a move. Joints that do not move set no limit; a move where nothing moves takes
    /// no time. Limits must be positive (callers validate them).
    pub fn new(joints: &[JointMove]) -> Profile {
        let mut speed = f64::INFINITY;
        let mut accel = f64::INFINITY;
        let mut decel = f64::INFINITY;
        let mut stop_decel = f64::INFINITY;
        for joint in joints {
            let distance = (joint.target - joint.start).abs();
            if distance > 0.0 {
                speed = speed.min(joint.max_speed / distance);
                accel = accel.min(joint.max_accel / distance);
                decel = decel.min(joint.max_decel / distance);
                stop_decel = stop_decel.min(joint.stop_decel / distance);
            }
        }
        let length = if speed.is_finite() { 1.0 } else { 0.0 };
        let (speed, accel, decel) = if length > 0.0 { (speed, accel, decel) } else { (1.0, 1.0, 1.0) };
        // Never a gentler stop than the move's own deceleration.
        let stop_decel = if stop_decel.is_finite() { stop_decel.max(decel) } else { decel };
        Profile {
            starts: joints.iter().map(|j| j.start).collect(),
            deltas: joints.iter().map(|j| j.target - j.start).collect(),
            speed,
            decel,
            stop_decel,
            main: plan(length, speed, accel, decel),
            stop: None,
        }
    }

    /// Slows the move to take `seconds` (AL's duration): the path's top speed lowered until
    /// its trapezoid, with the same acceleration and deceleration, lasts that long, so every
    /// joint starts and arrives together then. A move where nothing moves holds still for
    /// that long. When the move cannot be made that quickly within its limits, the shortest
    /// it takes is the error.
    pub fn stretch_to(&mut self, seconds: f64) -> Result<(), f64> {
        let least = self.main.duration();
        if seconds < least - 1e-9 {
            return Err(least);
        }
        if least == 0.0 {
            self.main.t_cruise = seconds;
            return Ok(());
        }
        let (accel, decel) = (self.main.accel, self.main.decel);
        // A whole move of the path (length 1) at top speed v takes 1/v + v/(2a) + v/(2d):
        // the smaller root of k v² - T v + 1 = 0 is the speed that takes T.
        let k = 0.5 / accel + 0.5 / decel;
        let discriminant = (seconds * seconds - 4.0 * k).max(0.0);
        let speed = (2.0 / (seconds + discriminant.sqrt())).min(self.speed);
        self.speed = speed;
        self.main = plan(1.0, speed, accel, decel);
        Ok(())
    }

    /// Seconds from start to rest (shorter once stopped early).
    pub fn duration(&self) -> f64 {
        match &self.stop {
            Some((t_stop, segments)) => t_stop + segments.duration(),
            None => self.main.duration(),
        }
    }

    fn path(&self, t: f64) -> (f64, f64) {
        match &self.stop {
            Some((t_stop, segments)) if t >= *t_stop => segments.sample(t - t_stop),
            _ => self.main.sample(t),
        }
    }

    /// Joint positions at `t` seconds after the start (clamped to the move's time span).
    pub fn positions(&self, t: f64) -> Vec<f64> {
        let (s, _) = self.path(t);
        self.starts.iter().zip(&self.deltas).map(|(start, delta)| start + delta * s).collect()
    }

    /// Joint velocities at `t`.
    pub fn velocities(&self, t: f64) -> Vec<f64> {
        let (_, v) = self.path(t);
        self.deltas.iter().map(|delta| delta * v).collect()
    }

    /// Stops the move early: from `t` on, the joints decelerate along the same path at their
    /// stopping limit until they are at rest.
    pub fn stop_from(&mut self, t: f64) {
        if self.stop.is_some() || t >= self.main.duration() {
            return;
        }
        let (s, v) = self.main.sample(t);
        let decel = self.stop_decel;
        let t_decel = if decel > 0.0 { v / decel } else { 0.0 };
        let segments = Segments { t_accel: 0.0, t_cruise: 0.0, t_decel, v0: v, v_peak: v, accel: 0.0, decel, s0: s };
        self.stop = Some((t, segments));
    }

    /// Whether [`Profile::stop_from`] was called.
    pub fn was_stopped(&self) -> bool {
        self.stop.is_some()
    }

    /// The path speed limit this profile was planned with (per second).
    pub fn path_speed_limit(&self) -> f64 {
        self.speed
    }
}

/// A move through corners (a planned path's): one [`Profile`] per straight segment, run one
/// after another, each coming to rest at its end, so the joints stay on the segments
/// between the corners (where the path was checked). A path of one segment is that
/// segment's profile exactly.
#[derive(Clone, Debug, PartialEq)]
pub struct Path {
    segments: Vec<Profile>,
    /// When each segment starts (s after the path's start).
    starts: Vec<f64>,
    /// Stopped early: the segment stopped in is the last.
    stopped: bool,
}

impl Path {
    /// The segments in order; the first starts at rest where the path starts, each next
    /// where the one before ends.
    pub fn new(segments: Vec<Profile>) -> Path {
        let mut starts = Vec::with_capacity(segments.len());
        let mut t = 0.0;
        for segment in &segments {
            starts.push(t);
            t += segment.duration();
        }
        Path { segments, starts, stopped: false }
    }

    /// The segment running at `t`, and the time into it.
    fn at(&self, t: f64) -> Option<(usize, f64)> {
        let i = self.starts.iter().rposition(|&start| start <= t).unwrap_or(0);
        Some((i, t - self.starts.get(i)?))
    }

    /// Seconds from start to rest (shorter once stopped early).
    pub fn duration(&self) -> f64 {
        match (self.starts.last(), self.segments.last()) {
            (Some(start), Some(last)) => start + last.duration(),
            _ => 0.0,
        }
    }

    /// Joint positions at `t` seconds after the start (clamped to the path's time span).
    pub fn positions(&self, t: f64) -> Vec<f64> {
        match self.at(t) {
            Some((i, local)) => self.segments[i].positions(local),
            None => Vec::new(),
        }
    }

    /// Stops the path early: from `t` on, the joints decelerate along the segment they are
    /// on at their stopping limit, and the segments after it are dropped.
    pub fn stop_from(&mut self, t: f64) {
        let Some((i, local)) = self.at(t) else { return };
        self.segments[i].stop_from(local);
        let dropped = self.segments.len() > i + 1;
        self.segments.truncate(i + 1);
        self.starts.truncate(i + 1);
        self.stopped |= dropped || self.segments[i].was_stopped();
    }

    /// Whether [`Path::stop_from`] stopped it before its end.
    pub fn was_stopped(&self) -> bool {
        self.stopped
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn joint(start: f64, target: f64, speed: f64, accel: f64) -> JointMove {
        JointMove { start, target, max_speed: speed, max_accel: accel, max_decel: accel, stop_decel: accel }
    }

    #[test]
    fn a_long_move_is_trapezoidal_and_ends_on_target() {
        // 20 in at 10 in/s with 20 in/s²: 0.5 s up, 1.5 s cruise, 0.5 s down.
        let profile = Profile::new(&[joint(0.0, 20.0, 10.0, 20.0)]);
        assert!((profile.duration() - 2.5).abs() < 1e-12);
        assert!((profile.velocities(1.0)[0] - 10.0).abs() < 1e-12);
        assert_eq!(profile.positions(10.0), vec![20.0]);
        assert!((profile.positions(0.5)[0] - 2.5).abs() < 1e-12);
    }

    #[test]
    fn a_short_move_is_triangular() {
        // 1 in with 10 in/s² both ways peaks at sqrt(10) in/s, taking 2 / sqrt(10) s.
        let profile = Profile::new(&[joint(5.0, 6.0, 100.0, 10.0)]);
        assert!((profile.duration() - 2.0 / 10f64.sqrt()).abs() < 1e-12);
        assert!((profile.positions(profile.duration())[0] - 6.0).abs() < 1e-12);
    }

    #[test]
    fn joints_start_and_arrive_together_within_their_limits() {
        let joints = [joint(0.0, 10.0, 20.0, 40.0), joint(0.0, -90.0, 180.0, 360.0), joint(3.0, 3.5, 2.0, 10.0)];
        let profile = Profile::new(&joints);
        let duration = profile.duration();
        let end = profile.positions(duration);
        for (joint, reached) in joints.iter().zip(&end) {
            assert!((reached - joint.target).abs() < 1e-9);
        }
        let dt = 1e-3;
        let mut t = 0.0;
        let mut previous = profile.velocities(0.0);
        while t < duration {
            t += dt;
            let velocities = profile.velocities(t);
            for ((joint, v), v_prev) in joints.iter().zip(&velocities).zip(&previous) {
                assert!(v.abs() <= joint.max_speed * (1.0 + 1e-9));
                assert!((v - v_prev).abs() / dt <= joint.max_accel * (1.0 + 1e-6));
            }
            previous = velocities;
        }
    }

    #[test]
    fn stopping_early_decelerates_at_the_limit() {
        let mut profile = Profile::new(&[joint(0.0, 20.0, 10.0, 20.0)]);
        profile.stop_from(1.0);
        // At full speed 10 in/s and 20 in/s², the stop takes 0.5 s and 2.5 in.
        let at_trip = profile.positions(1.0)[0];
        let rest = profile.positions(profile.duration())[0];
        assert!((profile.duration() - 1.5).abs() < 1e-12);
        assert!((rest - at_trip - 2.5).abs() < 1e-12);
        assert_eq!(profile.velocities(profile.duration()), vec![0.0]);
    }

    /// A move programmed to decelerate gently still stops at the joint's maximum: a monitor
    /// trip or an interrupt is not the end of the move the program planned.
    #[test]
    fn stopping_early_ignores_a_gentle_programmed_deceleration() {
        let gentle =
            JointMove { start: 0.0, target: 100.0, max_speed: 10.0, max_accel: 20.0, max_decel: 2.0, stop_decel: 40.0 };
        let mut profile = Profile::new(&[gentle]);
        profile.stop_from(1.0);
        // From 10 in/s at 40 in/s²: 0.25 s and 1.25 in (at the programmed 2 in/s², 25 in).
        let at_trip = profile.positions(1.0)[0];
        let rest = profile.positions(profile.duration())[0];
        assert!((profile.duration() - 1.25).abs() < 1e-12, "{}", profile.duration());
        assert!((rest - at_trip - 1.25).abs() < 1e-12, "{}", rest - at_trip);
    }

    /// AL's duration: every joint arrives together when asked, within its limits; a duration
    /// shorter than the limits allow is refused with the least; a move where nothing moves
    /// holds still.
    #[test]
    fn a_move_stretched_to_a_duration_takes_it() {
        let joints = [joint(0.0, 10.0, 20.0, 40.0), joint(0.0, 20.0, 90.0, 360.0)];
        let least = Profile::new(&joints).duration();
        for seconds in [least, least + 1e-3, 1.0, 3.0, 21.0] {
            let mut profile = Profile::new(&joints);
            assert_eq!(profile.stretch_to(seconds), Ok(()));
            assert!((profile.duration() - seconds).abs() < 1e-9, "{} for {seconds}", profile.duration());
            assert_eq!(profile.positions(seconds), vec![10.0, 20.0]);
            let peak = profile.velocities(seconds / 2.0);
            assert!(peak[0] <= 20.0 + 1e-9 && peak[1] <= 90.0 + 1e-9, "{peak:?}");
        }
        assert_eq!(Profile::new(&joints).stretch_to(least / 2.0), Err(least));
        let mut still = Profile::new(&[joint(1.0, 1.0, 1.0, 1.0)]);
        assert_eq!(still.stretch_to(2.0), Ok(()));
        assert_eq!((still.duration(), still.positions(1.0)), (2.0, vec![1.0]));
    }

    #[test]
    fn a_move_to_where_the_joints_are_takes_no_time() {
        let profile = Profile::new(&[joint(1.0, 1.0, 1.0, 1.0)]);
        assert_eq!(profile.duration(), 0.0);
        assert_eq!(profile.positions(0.0), vec![1.0]);
    }

    /// A path of two segments comes to rest at the corner between them, on each segment the
    /// joints go straight; stopped in the first, it never takes the second.
    #[test]
    fn a_path_rests_at_its_corners_and_a_stop_drops_what_follows() {
        let first = Profile::new(&[joint(0.0, 10.0, 5.0, 20.0), joint(0.0, 0.0, 5.0, 20.0)]);
        let second = Profile::new(&[joint(10.0, 10.0, 5.0, 20.0), joint(0.0, 4.0, 5.0, 20.0)]);
        let (t1, t2) = (first.duration(), second.duration());
        let mut path = Path::new(vec![first, second]);
        assert!((path.duration() - (t1 + t2)).abs() < 1e-12);
        assert_eq!(path.positions(t1), vec![10.0, 0.0]);
        assert!(path.positions(t1 * 0.5)[1] == 0.0 && path.positions(t1 + t2 * 0.5)[0] == 10.0);
        assert_eq!(path.positions(t1 + t2 + 1.0), vec![10.0, 4.0]);
        assert!(!path.was_stopped());
        path.stop_from(t1 * 0.5);
        assert!(path.was_stopped() && path.duration() < t1);
        let rest = path.positions(path.duration());
        assert!(rest[0] > 5.0 && rest[0] < 10.0 && rest[1] == 0.0, "{rest:?}");
    }
}
