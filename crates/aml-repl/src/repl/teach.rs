//! Teaching by pointing (issue 18, part 3): `:teach NAME` stores the tool frame where the
//! robot stands as the AML variable NAME (`:teach NAME joints`: the joint positions),
//! `:points` lists what was taught, and `:save FILE` writes it all as AML assignments, with a
//! comment of when and in which world, that `aml run FILE prog.aml` loads first.

use aml_core::Interpreter;
use aml_sim::sim::SimRobot;
use aml_sim::teach::{Pose, number, point_name};
use std::fmt::Write as _;
use std::path::Path;

struct Point {
    name: String,
    pose: Pose,
    /// Simulated time it was taught at (s).
    time_s: f64,
}

/// The points taught in this session, in the order taught (teaching a name again replaces it).
#[derive(Default)]
pub(super) struct Points {
    points: Vec<Point>,
}

impl Points {
    /// `:teach NAME [joints]`: stores where the robot is now as NAME, and says what it stored.
    pub(super) fn teach(
        &mut self,
        interp: &mut Interpreter,
        robot: &SimRobot,
        args: &[&str],
    ) -> Result<String, String> {
        let arms = robot.lock().model().arms.len();
        let usage = if arms == 1 {
            "usage: :teach NAME (the tool frame) or :teach NAME joints (the joint positions)".to_string()
        } else {
            let words = if arms == 2 { "arm2".to_string() } else { format!("arm2 ... arm{arms}") };
            format!("usage: :teach NAME (arm 1's tool frame), :teach NAME {words} (that arm's), or :teach NAME joints")
        };
        let arm_word = |word: &str| {
            let n: usize = word.get(..3).filter(|w| w.eq_ignore_ascii_case("arm"))?.len();
            word[n..].parse::<usize>().ok().filter(|a| (1..=arms).contains(a))
        };
        let (name, joints, arm) = match args {
            [name] => (*name, false, 0),
            [name, kind] if kind.eq_ignore_ascii_case("joints") => (*name, true, 0),
            [name, kind] if arm_word(kind).is_some() => (*name, false, arm_word(kind).unwrap_or(1) - 1),
            _ => return Err(usage),
        };
        let upper = point_name(name)?;
        let (pose, time_s) = {
            let sim = robot.lock();
            (Pose::of(&sim, joints, arm), sim.time())
        };
        interp.set_global(&upper, pose.value()).map_err(|e| format!("cannot teach {upper}: {}", e.message))?;
        let shown = format!("{upper} = {}", pose.aml());
        self.points.retain(|p| p.name != upper);
        self.points.push(Point { name: upper, pose, time_s });
        Ok(shown)
    }

    /// `:points`: each point taught, as AML, with the time it was taught at.
    pub(super) fn list(&self) -> String {
        if self.points.is_empty() {
            return "  nothing taught yet (:teach NAME)".to_string();
        }
        let mut text = String::new();
        for point in &self.points {
            let kind = if matches!(point.pose, Pose::Joints(_)) { "joints" } else { "tool frame" };
            let _ = writeln!(text, "  {} = {}  ({kind}, at {} s)", point.name, point.pose.aml(), number(point.time_s));
        }
        text.trim_end().to_string()
    }

    /// `:save FILE`: writes every point as an AML assignment. Refuses to replace a file that
    /// is not one it wrote, unless `force`.
    pub(super) fn save(&self, path: &Path, robot: &SimRobot, force: bool) -> Result<String, String> {
        if self.points.is_empty() {
            return Err("nothing taught yet (:teach NAME)".to_string());
        }
        const HEAD: &str = "-- Points taught with aml's :teach";
        if !force && path.exists() {
            let ours = std::fs::read_to_string(path).is_ok_and(|text| text.starts_with(HEAD));
            if !ours {
                return Err(format!(
                    "{} exists and was not written by :save; :save --force {} replaces it",
                    path.display(),
                    path.display()
                ));
            }
        }
        let (robot_name, world_name) = {
            let sim = robot.lock();
            (sim.model().name.clone(), sim.world().name.clone())
        };
        let mut text = format!(
            "{HEAD}, robot {robot_name}, world {world_name}, saved {}.\n-- Load before a program: aml run {} PROGRAM.aml\n",
            now_utc(),
            path.display()
        );
        for point in &self.points {
            let kind = if matches!(point.pose, Pose::Joints(_)) { "joint positions" } else { "tool frame" };
            let _ = writeln!(
                text,
                "{} = {};  -- {kind}, taught at {} s simulated",
                point.name,
                point.pose.aml(),
                number(point.time_s)
            );
        }
        std::fs::write(path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        Ok(format!(
            "saved {} point{} to {}",
            self.points.len(),
            if self.points.len() == 1 { "" } else { "s" },
            path.display()
        ))
    }
}

/// The time now, UTC, to the second (`2026-12-17 23:15:02 UTC`).
fn now_utc() -> String {
    utc(std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs()))
}

/// Seconds since 1970 as a UTC date and time.
fn utc(secs: u64) -> String {
    let aml_sim::calendar::Civil { year, month, day, hour, minute, second } = aml_sim::calendar::civil(secs);
    format!("{year:04}-{month:02}-{day:02} {hour:02}:{minute:02}:{second:02} UTC")
}

#[cfg(test)]
mod tests {
    #[test]
    fn utc_dates_are_the_calendar_s() {
        for (secs, date) in [
            (0, "1970-01-01 00:00:00 UTC"),
            (951_782_400, "2000-02-29 00:00:00 UTC"),
            (1_797_549_302, "2026-12-17 23:15:02 UTC"),
            (4_102_444_799, "2099-12-31 23:59:59 UTC"),
        ] {
            assert_eq!(super::utc(secs), date);
        }
    }
}
