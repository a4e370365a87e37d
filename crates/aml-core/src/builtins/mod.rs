//! The system subroutines, one family per file, and the table that names them.
//!
//! Each entry has its arity (checked before any argument is evaluated, and by `aml check`),
//! whether it needs a robot (such calls fail with `'NOROBOT'` before their arguments are
//! evaluated when none is attached), a signature and a one-line description for `:help`.

pub(crate) mod aggregates;
pub(crate) mod arith;
pub(crate) mod events;
pub mod frames;
pub(crate) mod geometric;
pub mod math;
pub(crate) mod output;
pub mod plan;
pub(crate) mod robot;
pub(crate) mod testing;

use crate::eval::Interpreter;
use crate::eval::exec::R;
use crate::value::Value;

/// The implementation of a system subroutine.
pub(crate) type BuiltinFn = fn(&mut Interpreter, Vec<Value>) -> R<Option<Value>>;

/// The families of system subroutines, as `:help` lists them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Family {
    /// Building and taking apart aggregates.
    Aggregates,
    /// Numbers and their operators, element-wise over aggregates.
    Arithmetic,
    /// Vectors, rotations and frames.
    Frames,
    /// Output, errors and control.
    Output,
    /// Assertions for `aml test`.
    Tests,
    /// Motion and sensing.
    Robot,
    /// Task planning: STRIPS plans, triangle tables, execution monitoring.
    Planning,
}

impl Family {
    /// Every family, in the order `:help` lists them.
    pub const ALL: [Family; 7] = [
        Family::Robot,
        Family::Frames,
        Family::Planning,
        Family::Aggregates,
        Family::Arithmetic,
        Family::Output,
        Family::Tests,
    ];

    /// Its heading.
    pub fn title(self) -> &'static str {
        match self {
            Family::Aggregates => "aggregates",
            Family::Arithmetic => "arithmetic",
            Family::Frames => "frames",
            Family::Output => "output, errors and control",
            Family::Tests => "tests",
            Family::Robot => "motion and sensing",
            Family::Planning => "task planning",
        }
    }
}

/// Identifies a system subroutine.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct BuiltinId(u16);

struct Def {
    family: Family,
    name: &'static str,
    min: usize,
    /// `None`: any number of arguments.
    max: Option<usize>,
    robot: bool,
    function: BuiltinFn,
    signature: &'static str,
    doc: &'static str,
}

const fn def(
    family: Family,
    name: &'static str,
    min: usize,
    max: Option<usize>,
    function: BuiltinFn,
    signature: &'static str,
    doc: &'static str,
) -> Def {
    Def { family, name, min, max, robot: false, function, signature, doc }
}

const fn robot_def(
    family: Family,
    name: &'static str,
    min: usize,
    max: Option<usize>,
    function: BuiltinFn,
    signature: &'static str,
    doc: &'static str,
) -> Def {
    Def { family, name, min, max, robot: true, function, signature, doc }
}

static TABLE: &[Def] = &[
    // Task planning.
    def(
        Family::Planning,
        "PLAN",
        2,
        Some(4),
        plan::plan_builtin,
        "PLAN(domain, problem [, search [, time_limit]])",
        "a STRIPS plan <<'UNSTACK', 'C', 'A'>, ...>: domain PDDL text or <<name, <params>, <pre>, <del>, <add>>, ...>, problem PDDL text or <state, goal>; search 'ASTAR LMCUT' (optimal, the default), 'GBFS HFF', 'BFS', 'UCS', 'GPS'",
    ),
    def(
        Family::Planning,
        "TRIANGLE",
        2,
        Some(4),
        plan::triangle,
        "TRIANGLE(domain, problem [, plan [, search]])",
        "the triangle table of a plan (planned with search if none is given), printed as the textbook's Fig. 10.14",
    ),
    def(
        Family::Planning,
        "KERNEL",
        2,
        Some(2),
        plan::kernel,
        "KERNEL(table, i)",
        "the facts of a triangle table's kernel i (n+1: the goal's)",
    ),
    def(Family::Planning, "TABLEPLAN", 1, Some(1), plan::table_plan, "TABLEPLAN(table)", "a triangle table's plan"),
    def(
        Family::Planning,
        "PLANEX",
        2,
        Some(4),
        plan::planex,
        "PLANEX(table, $SENSE [, bindings [, max_actions]])",
        "runs a plan under execution monitoring: senses the state ($SENSE returns its facts), runs the action of the highest kernel that holds (the subroutine named like its operator, - as _, or bound by <<'OP', $SUBR>, ...>), replans when none holds; returns the actions run",
    ),
    // Aggregates.
    def(
        Family::Aggregates,
        "SIZE",
        1,
        Some(1),
        aggregates::size,
        "SIZE(a)",
        "number of elements of an aggregate, or characters of a string",
    ),
    def(Family::Aggregates, "SHAPE", 1, Some(1), aggregates::size, "SHAPE(a)", "the same as SIZE"),
    def(Family::Aggregates, "IOTA", 1, Some(1), aggregates::iota, "IOTA(n)", "the aggregate <1, 2, ..., n>"),
    def(
        Family::Aggregates,
        "SUM",
        1,
        Some(1),
        aggregates::sum,
        "SUM(a)",
        "sum of the elements (element-wise for nested aggregates)",
    ),
    def(Family::Aggregates, "PROD", 1, Some(1), aggregates::prod, "PROD(a)", "product of the elements"),
    def(
        Family::Aggregates,
        "MIN",
        1,
        None,
        aggregates::min,
        "MIN(a) or MIN(x, y, ...)",
        "smallest element of an aggregate, or of the arguments",
    ),
    def(
        Family::Aggregates,
        "MAX",
        1,
        None,
        aggregates::max,
        "MAX(a) or MAX(x, y, ...)",
        "largest element of an aggregate, or of the arguments",
    ),
    def(
        Family::Aggregates,
        "REVERSE",
        1,
        Some(1),
        aggregates::reverse,
        "REVERSE(a)",
        "the elements (or characters) in reverse order",
    ),
    def(
        Family::Aggregates,
        "CONCAT",
        2,
        Some(2),
        aggregates::concat,
        "CONCAT(a, b)",
        "a joined with b, the same as a | b",
    ),
    def(Family::Aggregates, "EACH", 2, Some(2), aggregates::each, "EACH($F, a)", "F applied to every element of a"),
    def(
        Family::Aggregates,
        "APPLY",
        2,
        Some(2),
        aggregates::apply,
        "APPLY($F, args)",
        "F called with the elements of args as its arguments",
    ),
    // Arithmetic.
    def(Family::Arithmetic, "ABS", 1, Some(1), math::abs, "ABS(x)", "absolute value (element-wise)"),
    def(Family::Arithmetic, "SQRT", 1, Some(1), math::sqrt, "SQRT(x)", "square root (element-wise)"),
    def(Family::Arithmetic, "SIN", 1, Some(1), math::sin, "SIN(deg)", "sine of an angle in degrees (element-wise)"),
    def(Family::Arithmetic, "COS", 1, Some(1), math::cos, "COS(deg)", "cosine of an angle in degrees (element-wise)"),
    def(Family::Arithmetic, "TAN", 1, Some(1), math::tan, "TAN(deg)", "tangent of an angle in degrees (element-wise)"),
    def(Family::Arithmetic, "ASIN", 1, Some(1), math::asin, "ASIN(x)", "arc sine, in degrees (element-wise)"),
    def(Family::Arithmetic, "ACOS", 1, Some(1), math::acos, "ACOS(x)", "arc cosine, in degrees (element-wise)"),
    def(
        Family::Arithmetic,
        "ATAN2",
        2,
        Some(2),
        math::atan2,
        "ATAN2(y, x)",
        "the angle of the point (x, y), in degrees (element-wise)",
    ),
    def(Family::Arithmetic, "FLOOR", 1, Some(1), math::floor, "FLOOR(x)", "largest integer not above x (element-wise)"),
    def(
        Family::Arithmetic,
        "ROUND",
        1,
        Some(1),
        math::round,
        "ROUND(x)",
        "nearest integer, halves away from zero (element-wise)",
    ),
    def(
        Family::Arithmetic,
        "MOD",
        2,
        Some(2),
        math::modulo,
        "MOD(a, b)",
        "remainder of a / b with the sign of b (element-wise)",
    ),
    // Frames.
    def(
        Family::Frames,
        "EULERROT",
        1,
        Some(1),
        frames::eulerrot,
        "EULERROT(<rx, ry, rz>)",
        "rotation matrix Rz * Ry * Rx, angles in degrees",
    ),
    def(
        Family::Frames,
        "DOT",
        2,
        Some(2),
        frames::dot,
        "DOT(a, b)",
        "frame composition, frame times point, matrix products, or scalar product",
    ),
    def(
        Family::Frames,
        "INVERSE",
        1,
        Some(1),
        frames::inverse,
        "INVERSE(f)",
        "inverse of a frame or of a square matrix",
    ),
    def(Family::Frames, "CROSS", 2, Some(2), frames::cross, "CROSS(u, v)", "cross product of two 3-vectors"),
    def(Family::Frames, "NORM", 1, Some(1), frames::norm, "NORM(v)", "Euclidean length of a vector"),
    // Output and control.
    def(
        Family::Output,
        "DISPLAY",
        0,
        None,
        output::display,
        "DISPLAY(e1, e2, ...)",
        "prints the values separated by spaces, then a newline",
    ),
    def(
        Family::Output,
        "WRITE",
        0,
        None,
        output::write,
        "WRITE(e1, e2, ...)",
        "prints the values separated by spaces, without a newline",
    ),
    def(
        Family::Output,
        "STRING",
        1,
        Some(1),
        output::string,
        "STRING(x)",
        "the value as text, as DISPLAY would print it",
    ),
    def(
        Family::Output,
        "ABORT",
        0,
        Some(1),
        output::abort,
        "ABORT('message')",
        "ends the whole program (exit status 1); not catchable",
    ),
    def(
        Family::Output,
        "RAISE",
        1,
        Some(1),
        output::raise,
        "RAISE('message') or RAISE(ERR)",
        "raises a catchable 'USER' error, or re-raises a caught one",
    ),
    def(
        Family::Output,
        "RESULT",
        2,
        Some(2),
        output::result,
        "RESULT('name', value)",
        "reports a named number, string or aggregate for the run's row in a sweep",
    ),
    def(
        Family::Output,
        "TIME",
        0,
        Some(0),
        output::time,
        "TIME()",
        "simulated seconds since the start (0 without a robot)",
    ),
    // Tests (`aml test`).
    def(
        Family::Tests,
        "ASSERT",
        1,
        Some(2),
        testing::assert,
        "ASSERT(condition, 'message')",
        "an 'ASSERT' error unless the condition holds (a comparison reports both sides)",
    ),
    def(
        Family::Tests,
        "ASSERT_NEAR",
        3,
        Some(4),
        testing::assert_near,
        "ASSERT_NEAR(a, b, tolerance, 'message')",
        "an 'ASSERT' error unless numbers or aggregates a and b agree within tolerance, element by element",
    ),
    // Robot motion and sensing.
    robot_def(
        Family::Robot,
        "MOVE",
        2,
        Some(6),
        robot::move_abs,
        "MOVE(joints, goals [, profile] [, seconds] [, monitors] [, force])",
        "absolute move; all joints start and arrive together. A profile <speed, accel, decel> holds for every joint in its own units, or give one per joint: <<10, 40, 40>, <90, 360, 360>>; seconds (a number) makes the move take that long (AL's duration), a 'LIMIT' error when the joints cannot; a FORCE makes it compliant",
    ),
    robot_def(
        Family::Robot,
        "DMOVE",
        2,
        Some(6),
        robot::move_rel,
        "DMOVE(joints, deltas [, profile] [, seconds] [, monitors] [, force])",
        "relative move from where the joints are now, with MOVE's options",
    ),
    robot_def(
        Family::Robot,
        "SPEED",
        0,
        Some(1),
        robot::speed,
        "SPEED(f) or SPEED()",
        "sets the global speed fraction (0 < f <= 1), or returns it",
    ),
    robot_def(
        Family::Robot,
        "QPOSITION",
        0,
        Some(1),
        robot::qposition,
        "QPOSITION(joints) or QPOSITION()",
        "current position of joints (all joints without an argument)",
    ),
    robot_def(
        Family::Robot,
        "QFRAME",
        0,
        Some(1),
        robot::qframe,
        "QFRAME() or QFRAME(arm)",
        "the current tool frame in world coordinates (of arm 1, or of the arm numbered)",
    ),
    robot_def(
        Family::Robot,
        "ARMJOINTS",
        0,
        Some(1),
        robot::arm_joints,
        "ARMJOINTS() or ARMJOINTS(arm)",
        "the numbers of the joints that place the tool of arm 1 (or of the arm numbered)",
    ),
    robot_def(
        Family::Robot,
        "LOCATE",
        1,
        Some(1),
        robot::locate,
        "LOCATE(name)",
        "where a named object of the world is, as a frame (simulated vision)",
    ),
    robot_def(
        Family::Robot,
        "JOINTS",
        1,
        Some(2),
        robot::joints,
        "JOINTS(frame [, arm])",
        "values for ARMJOINTS(arm) that put the tool frame of arm (1 by default) at frame, or a 'REACH' error",
    ),
    robot_def(
        Family::Robot,
        "DELAY",
        1,
        Some(1),
        robot::delay,
        "DELAY(seconds)",
        "lets simulated time pass with the arm still",
    ),
    def(
        Family::Robot,
        "EVENT",
        1,
        Some(1),
        events::event,
        "EVENT('name')",
        "makes an event (or makes it again) with no signal, for SIGNAL and WAIT between COBEGIN's branches",
    ),
    def(
        Family::Robot,
        "SIGNAL",
        1,
        Some(1),
        events::signal,
        "SIGNAL('name')",
        "signals an event: one WAIT on it goes on (AL's semaphores: signals not yet waited for are kept)",
    ),
    def(
        Family::Robot,
        "WAIT",
        1,
        Some(2),
        events::wait,
        "WAIT('name' [, timeout_s])",
        "waits for a signal of an event and takes it: 1, or 0 when timeout_s of simulated time passed first",
    ),
    robot_def(
        Family::Robot,
        "MONITOR",
        4,
        Some(4),
        robot::monitor,
        "MONITOR(sensors, test, limit1, limit2)",
        "a guard over sensors: test 1 trips outside [limit1, limit2], test 2 inside",
    ),
    robot_def(
        Family::Robot,
        "QMONITOR",
        1,
        Some(1),
        robot::qmonitor,
        "QMONITOR(m)",
        "1 if m tripped during the latest move that used it, else 0",
    ),
    robot_def(
        Family::Robot,
        "QTRIP",
        1,
        Some(1),
        robot::qtrip,
        "QTRIP(m)",
        "<sensor, value, time, positions> of m's trip in the latest move that used it, or <>",
    ),
    robot_def(
        Family::Robot,
        "FORCE",
        2,
        Some(4),
        robot::force,
        "FORCE(axes, setpoints [, frame] [, compliance])",
        "a force control for a compliant move (AL's WITH FORCE): the wrist axes named (FX, FY, FZ; TX, TY, TZ) of the force frame (the tool frame unless given) press with these ozf (turn with these ozf*in, about the frame's origin) while the move's other axes follow its path; compliance <stiffness, damping [, speed]> (ozf/in, ozf*s/in, in/s; ozf*in/deg, ozf*in*s/deg, deg/s for torques) overrides the robot's, for all axes or one per axis",
    ),
    robot_def(
        Family::Robot,
        "AFFIX",
        3,
        Some(3),
        robot::affix,
        "AFFIX(name, to, offset)",
        "attaches the frame name to an object of the world, 'HAND' or 'TOOL', at offset in its frame (AL's AFFIX ... RIGIDLY): it follows what it is attached to, as the physics moves it",
    ),
    robot_def(Family::Robot, "UNFIX", 1, Some(1), robot::unfix, "UNFIX(name)", "detaches an affixed frame"),
    robot_def(
        Family::Robot,
        "WHERE",
        1,
        Some(1),
        robot::where_frame,
        "WHERE(name)",
        "where an affixed frame is now (world frames of the world file too)",
    ),
    robot_def(
        Family::Robot,
        "MOVETO",
        2,
        Some(6),
        robot::move_to,
        "MOVETO(what, goal [, profile] [, seconds] [, monitors] [, force])",
        "moves the arm so that the affixed frame what (on the hand, the tool or the part held) arrives at goal, a frame or an affixed frame's name (AL's MOVE bolt_tip TO beam_bore), with MOVE's options",
    ),
    robot_def(
        Family::Robot,
        "FREEMOVE",
        2,
        Some(4),
        geometric::freemove,
        "FREEMOVE(joints, goals [, profile] [, monitors])",
        "absolute move along a path planned to keep the arm, its gripper and what it holds clear of the world (the robot's planning margin, 0.1 in by default), through the path's corners as one move under the monitors; a 'NOPATH' error when the start or goal is not clear or no path is found within the planning limit",
    ),
    robot_def(
        Family::Robot,
        "FREEPATH",
        2,
        Some(2),
        geometric::freepath,
        "FREEPATH(joints, goals)",
        "the path FREEMOVE would take, without moving: the joints' values at its corners, from where they are now to goals; a 'NOPATH' error as FREEMOVE's",
    ),
    robot_def(
        Family::Robot,
        "GRASPS",
        1,
        Some(2),
        geometric::grasps,
        "GRASPS(name [, arm])",
        "the ways the hand can grasp the object name where it stands, best first: each <frame, opening, score, approach>, the tool frame at the grasp (Z along the approach, the fingers closing along its Y), the faces' distance apart (in), a score from 0 to 1 (less torque about the jaw axis, more clearance: higher) and how far back along the approach (in) a move onto it starts clear of the object; only grasps the arm reaches, its hand touching nothing on the way in",
    ),
    robot_def(
        Family::Robot,
        "OBJECTS",
        0,
        Some(1),
        geometric::objects,
        "OBJECTS(['FREE' | 'FIXED'])",
        "the names of the world's objects in order, or of those free to move (a hand can take them), or of those fixed to the world",
    ),
    robot_def(
        Family::Robot,
        "BOUNDS",
        1,
        Some(1),
        geometric::bounds,
        "BOUNDS(name)",
        "the box round the object name where it stands now: <least, greatest> corners (in)",
    ),
    robot_def(
        Family::Robot,
        "SENSOR",
        1,
        Some(1),
        robot::sensor,
        "SENSOR(s)",
        "current reading of a sensor, or an aggregate of readings",
    ),
];

impl BuiltinId {
    fn def(self) -> &'static Def {
        &TABLE[self.0 as usize]
    }

    /// Every system subroutine.
    pub fn all() -> impl Iterator<Item = BuiltinId> {
        (0..TABLE.len() as u16).map(BuiltinId)
    }

    /// The name, upper-case.
    pub fn name(self) -> &'static str {
        self.def().name
    }

    /// (least, most) number of arguments; `None` for no upper bound.
    pub fn arity(self) -> (usize, Option<usize>) {
        (self.def().min, self.def().max)
    }

    /// Whether it drives or reads the robot.
    pub fn needs_robot(self) -> bool {
        self.def().robot
    }

    /// How it is called.
    pub fn signature(self) -> &'static str {
        self.def().signature
    }

    /// One line saying what it does.
    pub fn doc(self) -> &'static str {
        self.def().doc
    }

    /// The family it belongs to.
    pub fn family(self) -> Family {
        self.def().family
    }

    pub(crate) fn function(self) -> BuiltinFn {
        self.def().function
    }
}

/// The system subroutine with this (upper-case) name.
pub fn lookup(name: &str) -> Option<BuiltinId> {
    TABLE.iter().position(|d| d.name == name).map(|idx| BuiltinId(idx as u16))
}

/// The first argument. The arity check runs before any builtin, so it is there; the
/// fallback only keeps this total.
pub(crate) fn one_arg(args: Vec<Value>) -> Value {
    args.into_iter().next().unwrap_or(Value::Int(0))
}

/// The first two arguments (see [`one_arg`]).
pub(crate) fn two_args(args: Vec<Value>) -> (Value, Value) {
    let mut args = args.into_iter();
    (args.next().unwrap_or(Value::Int(0)), args.next().unwrap_or(Value::Int(0)))
}

/// A `'TYPE'` error for argument `n` (1-based) of `name`.
pub(crate) fn arg_type_error(name: &str, n: usize, expected: &str, found: &Value) -> crate::diagnostics::RuntimeError {
    crate::diagnostics::RuntimeError::new(
        crate::diagnostics::ErrorKind::Type,
        format!("argument {n} of {name} must be {expected}, found {}", found.describe()),
    )
}
