//! Motion planning in configuration space (textbook section 10.8: the arm's free space, found
//! by search): RRT-Connect (Kuffner and LaValle, 2000) with the path shortened afterwards by
//! random shortcuts, over any test of whether a configuration is clear. The geometry (what
//! "clear" means: the arm, its gripper and what it holds kept a margin from the world) is
//! the caller's; this module knows only points of a box in R^n.
//!
//! The test of a configuration gives its room: `None` when it is not clear, else how far
//! every point of the arm may move from it and stay clear (the caller's distance from the
//! world less what it keeps in reserve). A joint's weight is how far one unit of it can move
//! a point, so the weighted sum of the joints' changes bounds how far any point moves; a
//! segment is checked by marching along it, each step as long as the room at the last
//! configuration allows and at least the resolution (a bool test gives no room: then the
//! checks are a resolution apart, and the test must keep a margin larger than the
//! resolution). In open space one check covers a whole step; near obstacles they close up.
//! Deterministic: the same space, endpoints, limits, seed and test give the same path, on
//! every machine (the generator is SplitMix64; nothing depends on time or addresses).

use thiserror::Error;

/// The configuration space: a box of joint values, and how far one unit of each joint
/// counts: at most how far it moves a point of the arm (so inches and degrees share a
/// metric: a weight of 0.05 on a joint in degrees makes 20 degrees as far as 1 inch).
#[derive(Clone, Debug, PartialEq)]
pub struct Space {
    /// The least value of each joint.
    pub lower: Vec<f64>,
    /// The greatest value of each joint.
    pub upper: Vec<f64>,
    /// Each joint's weight in the distance.
    pub weights: Vec<f64>,
    /// Sets of joints (indices) that together move a point by no more than the Euclidean
    /// norm of their weighted changes: slides at right angles to each other, ahead of any
    /// turn (a gantry's X, Y and Z). Every other joint moves a point by at most its weighted
    /// change, and the joints' moves add up.
    pub orthogonal: Vec<Vec<usize>>,
}

impl Space {
    /// The weighted Euclidean distance between two configurations.
    pub fn distance(&self, a: &[f64], b: &[f64]) -> f64 {
        a.iter().zip(b).zip(&self.weights).map(|((x, y), w)| (w * (x - y)).powi(2)).sum::<f64>().sqrt()
    }

    /// The most any point of the arm moves from `a` to `b` (in the weights' units): the
    /// Euclidean norm of each orthogonal set's weighted changes, plus every other joint's.
    pub fn sweep(&self, a: &[f64], b: &[f64]) -> f64 {
        let change = |k: usize| self.weights[k] * (b[k] - a[k]).abs();
        let grouped: f64 =
            self.orthogonal.iter().map(|set| set.iter().map(|&k| change(k).powi(2)).sum::<f64>().sqrt()).sum();
        let alone: f64 =
            (0..self.dim()).filter(|k| !self.orthogonal.iter().any(|set| set.contains(k))).map(change).sum();
        grouped + alone
    }

    /// The number of joints.
    pub fn dim(&self) -> usize {
        self.lower.len()
    }

    fn check(&self, what: &str, q: &[f64]) -> Result<(), MotionError> {
        if q.len() != self.dim() {
            return Err(MotionError::Input(format!("the {what} has {} joints; the space has {}", q.len(), self.dim())));
        }
        for (i, ((&x, &lo), &hi)) in q.iter().zip(&self.lower).zip(&self.upper).enumerate() {
            if !x.is_finite() || x < lo || x > hi {
                return Err(MotionError::Input(format!(
                    "joint {} of the {what} is {x}, outside its travel {lo} to {hi}",
                    i + 1
                )));
            }
        }
        Ok(())
    }
}

/// How hard the planner tries, and how finely it checks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    /// Most random samples before it gives up (`MotionError::NoPath`).
    pub max_samples: usize,
    /// The longest step a tree grows by (weighted distance).
    pub step: f64,
    /// The shortest step between the configurations checked along a segment (in the units
    /// the weights measure: how far a point moves), whatever room the test gives.
    pub resolution: f64,
    /// Shortcuts tried on the path found.
    pub shortcuts: usize,
}

impl Default for Limits {
    fn default() -> Limits {
        Limits { max_samples: 20_000, step: 2.0, resolution: 0.05, shortcuts: 200 }
    }
}

/// Why there is no path.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum MotionError {
    /// The start is not clear.
    #[error("the start is not clear")]
    StartBlocked,
    /// The goal is not clear.
    #[error("the goal is not clear")]
    GoalBlocked,
    /// None was found within the samples allowed.
    #[error("no path found in {samples} samples")]
    NoPath {
        /// The samples drawn.
        samples: usize,
    },
    /// The caller's stop said to stop.
    #[error("stopped")]
    Stopped,
    /// The space, limits or endpoints are not usable.
    #[error("{0}")]
    Input(String),
}

/// A path found: its waypoints from start to goal, each segment between them clear.
#[derive(Clone, Debug, PartialEq)]
pub struct Path {
    /// The configurations in order, the start first and the goal last.
    pub waypoints: Vec<Vec<f64>>,
    /// The random samples the search drew.
    pub samples: usize,
    /// The configurations tested.
    pub checks: usize,
}

impl Path {
    /// Its length in the space's metric.
    pub fn length(&self, space: &Space) -> f64 {
        self.waypoints.windows(2).map(|w| space.distance(&w[0], &w[1])).sum()
    }
}

/// SplitMix64: a small seeded generator, the same numbers on every machine.
#[derive(Clone, Debug)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// A generator from a seed.
    pub fn new(seed: u64) -> SplitMix64 {
        SplitMix64(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A uniform sample in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// A uniform index below `n` (`n` > 0).
    pub fn below(&mut self, n: usize) -> usize {
        ((self.unit() * n as f64) as usize).min(n.saturating_sub(1))
    }
}

/// The test of configurations, counted.
struct Checker<'a> {
    space: &'a Space,
    clear: &'a mut dyn FnMut(&[f64]) -> Option<f64>,
    resolution: f64,
    checks: usize,
}

impl Checker<'_> {
    /// The room a configuration has (`None`: it is not clear).
    fn point(&mut self, q: &[f64]) -> Option<f64> {
        self.checks += 1;
        (self.clear)(q)
    }

    /// Whether the segment from `a` to `b` is clear: marching from `a`, each configuration
    /// checked says how far the next may be (its room: no point of the arm moves farther
    /// than the weighted sum of the joints' changes), at least `resolution`; `b` last.
    fn segment(&mut self, a: &[f64], b: &[f64]) -> bool {
        // The most any point moves per unit of the segment's parameter.
        let sweep = self.space.sweep(a, b);
        let mut q = a.to_vec();
        let mut t = 0.0;
        loop {
            let Some(room) = self.point(&q) else { return false };
            if t >= 1.0 || sweep == 0.0 {
                return true;
            }
            t = (t + room.max(self.resolution) / sweep).min(1.0);
            for (k, x) in q.iter_mut().enumerate() {
                *x = if t >= 1.0 { b[k] } else { a[k] + (b[k] - a[k]) * t };
            }
        }
    }
}

/// One tree of RRT-Connect: configurations and each one's parent.
struct Tree {
    nodes: Vec<Vec<f64>>,
    parents: Vec<usize>,
}

impl Tree {
    fn new(root: Vec<f64>) -> Tree {
        Tree { nodes: vec![root], parents: vec![0] }
    }

    fn nearest(&self, space: &Space, q: &[f64]) -> usize {
        let mut best = (0, f64::INFINITY);
        for (i, node) in self.nodes.iter().enumerate() {
            let d = space.distance(node, q);
            if d < best.1 {
                best = (i, d);
            }
        }
        best.0
    }

    fn add(&mut self, q: Vec<f64>, parent: usize) -> usize {
        self.nodes.push(q);
        self.parents.push(parent);
        self.nodes.len() - 1
    }

    /// The configurations from the root to `i`.
    fn to_root(&self, mut i: usize) -> Vec<Vec<f64>> {
        let mut out = vec![self.nodes[i].clone()];
        while i != 0 {
            i = self.parents[i];
            out.push(self.nodes[i].clone());
        }
        out.reverse();
        out
    }
}

/// What growing a tree towards a configuration did.
enum Grown {
    /// It reached it (the node's index).
    Reached(usize),
    /// It grew a step (the new node's index).
    Advanced(usize),
    /// The step was blocked.
    Trapped,
}

/// One step of at most `step` from the nearest node towards `target`.
fn extend(tree: &mut Tree, checker: &mut Checker<'_>, step: f64, target: &[f64]) -> Grown {
    let space = checker.space;
    let near = tree.nearest(space, target);
    let from = tree.nodes[near].clone();
    let d = space.distance(&from, target);
    let (to, reached) = if d <= step {
        (target.to_vec(), true)
    } else {
        let t = step / d;
        (from.iter().zip(target).map(|(a, b)| a + (b - a) * t).collect(), false)
    };
    if !checker.segment(&from, &to) {
        return Grown::Trapped;
    }
    let i = tree.add(to, near);
    if reached { Grown::Reached(i) } else { Grown::Advanced(i) }
}

/// A path from `start` to `goal` whose segments are all clear, or why there is none. `clear`
/// says whether a configuration is; `stop` is asked now and then whether to give up.
pub fn plan(
    space: &Space,
    start: &[f64],
    goal: &[f64],
    limits: &Limits,
    seed: u64,
    clear: &mut dyn FnMut(&[f64]) -> Option<f64>,
    stop: &dyn Fn() -> bool,
) -> Result<Path, MotionError> {
    if space.upper.len() != space.dim() || space.weights.len() != space.dim() || space.dim() == 0 {
        return Err(MotionError::Input("the space's bounds and weights must have one value per joint".into()));
    }
    let mut grouped = Vec::new();
    for &k in space.orthogonal.iter().flatten() {
        if k >= space.dim() || grouped.contains(&k) {
            return Err(MotionError::Input(
                "each joint of an orthogonal set must be one of the space's, in one set".into(),
            ));
        }
        grouped.push(k);
    }
    if space.weights.iter().any(|w| !(w.is_finite() && *w > 0.0)) {
        return Err(MotionError::Input("every joint's weight must be a number above 0".into()));
    }
    if !(limits.step > 0.0 && limits.resolution > 0.0 && limits.step.is_finite() && limits.resolution.is_finite()) {
        return Err(MotionError::Input("the step and the resolution must be numbers above 0".into()));
    }
    space.check("start", start)?;
    space.check("goal", goal)?;
    let mut checker = Checker { space, clear, resolution: limits.resolution, checks: 0 };
    if checker.point(start).is_none() {
        return Err(MotionError::StartBlocked);
    }
    if checker.point(goal).is_none() {
        return Err(MotionError::GoalBlocked);
    }
    if checker.segment(start, goal) {
        return Ok(Path { waypoints: vec![start.to_vec(), goal.to_vec()], samples: 0, checks: checker.checks });
    }
    let mut rng = SplitMix64::new(seed);
    // `a` grows towards samples, `b` connects to what `a` grew; they swap each round.
    let (mut a, mut b) = (Tree::new(start.to_vec()), Tree::new(goal.to_vec()));
    let mut a_is_start = true;
    for samples in 1..=limits.max_samples {
        if samples % 64 == 0 && stop() {
            return Err(MotionError::Stopped);
        }
        let target = sample(space, start, goal, &mut rng, samples % 2 == 0);
        let grown = match extend(&mut a, &mut checker, limits.step, &target) {
            Grown::Reached(i) | Grown::Advanced(i) => i,
            Grown::Trapped => {
                std::mem::swap(&mut a, &mut b);
                a_is_start = !a_is_start;
                continue;
            }
        };
        let q = a.nodes[grown].clone();
        // Connect: b grows towards q until it reaches it or is blocked.
        let joined = loop {
            match extend(&mut b, &mut checker, limits.step, &q) {
                Grown::Reached(j) => break Some(j),
                Grown::Advanced(_) => continue,
                Grown::Trapped => break None,
            }
        };
        if let Some(j) = joined {
            let mut first = a.to_root(grown);
            let mut second = b.to_root(j);
            second.pop(); // q, which `first` ends with
            second.reverse();
            first.extend(second);
            if !a_is_start {
                first.reverse();
            }
            let waypoints = shortcut(first, &mut checker, &mut rng, limits.shortcuts);
            return Ok(Path { waypoints, samples, checks: checker.checks });
        }
        std::mem::swap(&mut a, &mut b);
        a_is_start = !a_is_start;
    }
    Err(MotionError::NoPath { samples: limits.max_samples })
}

/// A random configuration: uniform in the space, or (`near`) uniform in a box round a
/// random point of the straight line from `start` to `goal`, reaching as far from it in each
/// joint as the two are apart (in the metric), clamped to the space. Half the samples near
/// the line keep the path from wandering far in joints that need not move (a wrist turned
/// half round on the way over a wall); the other half, uniform, keep the search complete.
fn sample(space: &Space, start: &[f64], goal: &[f64], rng: &mut SplitMix64, near: bool) -> Vec<f64> {
    if !near {
        return space.lower.iter().zip(&space.upper).map(|(lo, hi)| lo + (hi - lo) * rng.unit()).collect();
    }
    let reach = space.distance(start, goal);
    let u = rng.unit();
    (0..space.dim())
        .map(|k| {
            let on_line = start[k] + (goal[k] - start[k]) * u;
            let spread = reach / space.weights[k];
            (on_line + spread * (2.0 * rng.unit() - 1.0)).clamp(space.lower[k], space.upper[k])
        })
        .collect()
}

/// Shortcut rounds in a row that shorten the path by less than a thousandth before the
/// shortening stops.
const IDLE_SHORTCUTS: usize = 15;

/// The path shortened: up to `rounds` times (stopping after 40 in a row gain less than a thousandth), two random points on it (on its segments, not only
/// its waypoints) are joined when that is shorter and clear: every other round straight
/// (every joint at once), and in the others in one joint only, that joint going evenly
/// from its value at one point to its value at the other while the rest keep to the path
/// (a partial shortcut: it takes out a wrist's wandering the straight shortcut cannot,
/// as the other joints' detour is still needed). Then waypoints whose neighbours see each
/// other are dropped. Never longer than it was.
fn shortcut(mut path: Vec<Vec<f64>>, checker: &mut Checker<'_>, rng: &mut SplitMix64, rounds: usize) -> Vec<Vec<f64>> {
    let space = checker.space;
    let lerp = |a: &[f64], b: &[f64], t: f64| -> Vec<f64> { a.iter().zip(b).map(|(x, y)| x + (y - x) * t).collect() };
    let length = |points: &[Vec<f64>]| points.windows(2).map(|w| space.distance(&w[0], &w[1])).sum::<f64>();
    let mut idle = 0;
    for round in 0..rounds {
        if path.len() < 3 || idle >= IDLE_SHORTCUTS {
            break;
        }
        idle += 1;
        let (mut i, mut j) = (rng.below(path.len() - 1), rng.below(path.len() - 1));
        if i > j {
            std::mem::swap(&mut i, &mut j);
        }
        let (s, t) = (rng.unit(), rng.unit());
        let joint = rng.below(space.dim());
        if j < i + 1 {
            continue;
        }
        let p = lerp(&path[i], &path[i + 1], s);
        let q = lerp(&path[j], &path[j + 1], t);
        // What it replaces: p, path[i+1] ... path[j], q.
        let mut old = vec![p.clone()];
        old.extend_from_slice(&path[i + 1..=j]);
        old.push(q.clone());
        let before = length(&old);
        let new = if round % 2 == 0 {
            vec![p, q]
        } else {
            // The joint evenly along the old stretch, by its length.
            let mut new = old.clone();
            let mut along = 0.0;
            for k in 1..new.len() - 1 {
                along += space.distance(&old[k - 1], &old[k]);
                new[k][joint] = p[joint] + (q[joint] - p[joint]) * (along / before.max(f64::MIN_POSITIVE));
            }
            new
        };
        if length(&new) + 1e-9 >= before || !new.windows(2).all(|w| checker.segment(&w[0], &w[1])) {
            continue;
        }
        // Only a gain of a thousandth of the path's length counts as progress.
        if before - length(&new) > 1e-3 * length(&path) {
            idle = 0;
        }
        let mut shorter = path[..=i].to_vec();
        shorter.extend(new);
        shorter.extend_from_slice(&path[j + 1..]);
        path = shorter;
    }
    // Waypoints a straight segment can skip.
    let mut k = 1;
    while k + 1 < path.len() {
        if checker.segment(&path[k - 1], &path[k + 1]) {
            path.remove(k);
        } else {
            k += 1;
        }
    }
    path
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square() -> Space {
        Space { lower: vec![0.0, 0.0], upper: vec![10.0, 10.0], weights: vec![1.0, 1.0], orthogonal: vec![] }
    }

    /// A wall at 4 <= x <= 6 from y = 0 up to y = 8, grown by `margin`: the way round is
    /// over its top.
    fn wall_by(q: &[f64], margin: f64) -> bool {
        !((4.0 - margin..=6.0 + margin).contains(&q[0]) && q[1] <= 8.0 + margin)
    }

    /// The planner keeps 0.1 clear of the wall (its checks 0.05 apart cannot then miss it).
    fn wall(q: &[f64]) -> bool {
        wall_by(q, 0.1)
    }

    /// The wall itself.
    fn bare_wall(q: &[f64]) -> bool {
        wall_by(q, 0.0)
    }

    /// A yes-or-no test as the planner takes it: no room beyond the resolution.
    fn room(clear: impl Fn(&[f64]) -> bool) -> impl FnMut(&[f64]) -> Option<f64> {
        move |q| clear(q).then_some(0.0)
    }

    fn run(seed: u64, clear: fn(&[f64]) -> bool) -> Result<Path, MotionError> {
        plan(&square(), &[1.0, 1.0], &[9.0, 1.0], &Limits::default(), seed, &mut room(clear), &|| false)
    }

    /// Every segment checked far more finely than the planner did.
    fn densely_clear(path: &Path, clear: fn(&[f64]) -> bool) -> bool {
        path.waypoints.windows(2).all(|w| {
            (0..=1000).all(|i| {
                let t = f64::from(i) / 1000.0;
                clear(&[w[0][0] + (w[1][0] - w[0][0]) * t, w[0][1] + (w[1][1] - w[0][1]) * t])
            })
        })
    }

    #[test]
    fn a_path_goes_round_the_wall_and_every_segment_is_clear() {
        let path = run(1, wall).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(path.waypoints.first(), Some(&vec![1.0, 1.0]));
        assert_eq!(path.waypoints.last(), Some(&vec![9.0, 1.0]));
        assert!(densely_clear(&path, bare_wall));
        assert!(path.waypoints.iter().any(|q| q[1] > 8.0), "{:?}", path.waypoints);
        // Over the wall's top: not much longer than the shortest (two legs of about 10.6).
        let length = path.length(&square());
        assert!(length > 7.0 + 7.0 && length < 1.3 * 21.3, "{length}");
    }

    #[test]
    fn the_same_seed_gives_the_same_path_and_others_valid_ones() {
        assert_eq!(run(7, wall), run(7, wall));
        for seed in 0..20 {
            let path = run(seed, wall).unwrap_or_else(|e| panic!("{e}"));
            assert!(densely_clear(&path, bare_wall), "seed {seed}");
        }
    }

    #[test]
    fn a_clear_straight_line_is_the_path() {
        let path = run(1, |_| true).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(path.waypoints, vec![vec![1.0, 1.0], vec![9.0, 1.0]]);
        assert_eq!(path.samples, 0);
    }

    #[test]
    fn no_path_blocked_ends_and_bad_input_are_errors() {
        // The goal walled in: a box round (9, 1).
        let boxed = |q: &[f64]| !(q[0] >= 7.5 && q[1] <= 2.5 && !(q[0] > 8.0 && q[1] < 2.0));
        let mut test = room(boxed);
        let limits = Limits { max_samples: 300, ..Limits::default() };
        let result = plan(&square(), &[1.0, 1.0], &[9.0, 1.0], &limits, 1, &mut test, &|| false);
        assert_eq!(result, Err(MotionError::NoPath { samples: 300 }));
        let blocked = |q: &[f64]| q[0] > 2.0;
        assert_eq!(run(1, blocked), Err(MotionError::StartBlocked));
        let blocked = |q: &[f64]| q[0] < 8.0;
        assert_eq!(run(1, blocked), Err(MotionError::GoalBlocked));
        let mut free = room(|_| true);
        let outside = plan(&square(), &[1.0, 11.0], &[9.0, 1.0], &Limits::default(), 1, &mut free, &|| false);
        assert!(matches!(outside, Err(MotionError::Input(m)) if m.contains("joint 2 of the start is 11")));
        let short = plan(&square(), &[1.0], &[9.0, 1.0], &Limits::default(), 1, &mut free, &|| false);
        assert!(matches!(short, Err(MotionError::Input(_))));
        let flat = Space { weights: vec![1.0, 0.0], ..square() };
        assert!(matches!(
            plan(&flat, &[1.0, 1.0], &[9.0, 1.0], &Limits::default(), 1, &mut free, &|| false),
            Err(MotionError::Input(_))
        ));
    }

    #[test]
    fn a_stop_stops_the_search() {
        let mut test = room(|q| q[0] < 5.0 || q[0] > 5.5);
        let wide =
            Space { lower: vec![0.0, -1e6], upper: vec![10.0, 1e6], weights: vec![1.0, 1.0], orthogonal: vec![] };
        let result = plan(&wide, &[1.0, 1.0], &[9.0, 1.0], &Limits::default(), 1, &mut test, &|| true);
        assert_eq!(result, Err(MotionError::Stopped));
    }

    /// Six joints (three in inches, three in degrees weighted 1/20), a box obstacle between
    /// the ends in the first three: found, clear, and shortened.
    #[test]
    fn six_joints_round_a_box() {
        let space = Space {
            lower: vec![0.0, 0.0, 0.0, -180.0, -90.0, -180.0],
            upper: vec![40.0, 30.0, 24.0, 180.0, 90.0, 180.0],
            weights: vec![1.0, 1.0, 1.0, 0.05, 0.05, 0.05],
            orthogonal: vec![vec![0, 1, 2]],
        };
        let grown = |q: &[f64], m: f64| {
            !((15.0 - m..=25.0 + m).contains(&q[0]) && (5.0 - m..=25.0 + m).contains(&q[1]) && q[2] <= 18.0 + m)
        };
        let obstacle = |q: &[f64]| grown(q, 0.0);
        let mut test = room(|q| grown(q, 0.1));
        let start = [5.0, 15.0, 2.0, 0.0, 0.0, 0.0];
        let goal = [35.0, 15.0, 2.0, 90.0, 0.0, 0.0];
        let path =
            plan(&space, &start, &goal, &Limits::default(), 3, &mut test, &|| false).unwrap_or_else(|e| panic!("{e}"));
        for w in path.waypoints.windows(2) {
            for i in 0..=2000 {
                let t = f64::from(i) / 2000.0;
                let q: Vec<f64> = w[0].iter().zip(&w[1]).map(|(a, b)| a + (b - a) * t).collect();
                assert!(obstacle(&q), "{q:?} on {:?}", path.waypoints);
            }
        }
        // Over the box (z above 18) or round it (y outside 5..25): not far from the shortest.
        assert!(path.length(&space) < 1.5 * (30.0f64.hypot(32.0) + 4.5), "{}", path.length(&space));
    }

    /// A test that gives its room (the distance from a disc, less half the margin) is
    /// checked far less often than a yes-or-no one on the same disc, and its path is as clear.
    #[test]
    fn room_lets_the_checks_stride_in_open_space() {
        let distance = |q: &[f64]| (q[0] - 5.0).hypot(q[1] - 5.0) - 2.0;
        let mut with_room = |q: &[f64]| (distance(q) > 0.1).then(|| distance(q) - 0.05);
        let mut yes_or_no = room(|q| distance(q) > 0.1);
        let (start, goal) = ([1.0, 5.0], [9.0, 5.0]);
        let limits = Limits::default();
        let strided = plan(&square(), &start, &goal, &limits, 1, &mut with_room, &|| false);
        let strided = strided.unwrap_or_else(|e| panic!("{e}"));
        let dense = plan(&square(), &start, &goal, &limits, 1, &mut yes_or_no, &|| false);
        let dense = dense.unwrap_or_else(|e| panic!("{e}"));
        assert!(strided.checks * 3 < dense.checks, "{} against {}", strided.checks, dense.checks);
        for w in strided.waypoints.windows(2) {
            for i in 0..=1000 {
                let t = f64::from(i) / 1000.0;
                let q = [w[0][0] + (w[1][0] - w[0][0]) * t, w[0][1] + (w[1][1] - w[0][1]) * t];
                assert!(distance(&q) > 0.05 - 1e-9, "{q:?}");
            }
        }
    }
}
