//! Robot motion and sensing: the argument checking of `MOVE`, `DMOVE`, `SPEED`,
//! `QPOSITION`, `QFRAME`, `JOINTS`, `DELAY`, `MONITOR`, `QMONITOR`, `QTRIP`, `SENSOR`,
//! done once here for every robot, before a [`crate::robot::Robot`] is asked to act.

use super::frames::{frame_of, frame_value};
use crate::diagnostics::{ErrorKind, RuntimeError};
use crate::eval::Interpreter;
use crate::eval::cobegin::{Reply, Wait};
use crate::eval::exec::R;
use crate::robot::{
    Affixed, Compliance, ForceControl, ForceValue, MonitorHandle, MonitorSpec, MonitorTest, MoveOutcome, MoveRequest,
    Profile, Robot, RobotInfo,
};
use crate::value::Value;
use std::sync::Arc;

/// Tolerance on travel limits, so a target computed as 40.000000000001 is still 40.
const LIMIT_EPS: f64 = 1e-9;

pub(super) fn robot_of(interp: &Interpreter) -> Result<&dyn Robot, RuntimeError> {
    interp
        .robot
        .as_deref()
        .ok_or_else(|| RuntimeError::new(ErrorKind::NoRobot, "this call needs a robot, and no robot is attached"))
}

fn joint_number(info: &RobotInfo, value: &Value) -> Result<usize, RuntimeError> {
    let number = match value {
        Value::Int(v) => *v,
        Value::Real(v) if v.fract() == 0.0 && v.abs() < 1e9 => *v as i64,
        other => {
            return Err(RuntimeError::new(
                ErrorKind::Type,
                format!("a joint is given by its number or name, found {}", other.describe()),
            ));
        }
    };
    let n = info.joints.len();
    if number < 1 || number as usize > n {
        return Err(RuntimeError::new(
            ErrorKind::Value,
            format!("there is no joint {number}: the robot has joints 1 to {n}"),
        ));
    }
    Ok(number as usize - 1)
}

/// The joints argument: one joint (the result is then a single number) or an aggregate.
fn joint_list(info: &RobotInfo, value: &Value) -> Result<(Vec<usize>, bool), RuntimeError> {
    match value {
        Value::Agg(agg) => {
            if agg.items().is_empty() {
                return Err(RuntimeError::new(ErrorKind::Value, "the joint list is empty"));
            }
            let mut joints = Vec::with_capacity(agg.items().len());
            for item in agg.items() {
                let joint = joint_number(info, item)?;
                if joints.contains(&joint) {
                    return Err(RuntimeError::new(ErrorKind::Value, format!("joint {} is named twice", joint + 1)));
                }
                joints.push(joint);
            }
            Ok((joints, false))
        }
        single => Ok((vec![joint_number(info, single)?], true)),
    }
}

/// One number per joint (or axis: `noun` is the singular and plural): `what` names them.
fn goal_list(
    value: &Value,
    n_joints: usize,
    single: bool,
    what: &str,
    noun: [&str; 2],
) -> Result<Vec<f64>, RuntimeError> {
    if single && let Some(goal) = value.as_f64() {
        return Ok(vec![goal]);
    }
    let Some(items) = value.as_agg() else {
        return Err(RuntimeError::new(
            ErrorKind::Type,
            format!("the {what} must be a number or an aggregate of numbers, found {}", value.describe()),
        ));
    };
    if items.len() != n_joints {
        return Err(RuntimeError::new(
            ErrorKind::Shape,
            format!("{n_joints} {} but {} {what}", noun[usize::from(n_joints != 1)], items.len()),
        ));
    }
    items
        .iter()
        .map(|item| {
            item.as_f64().ok_or_else(|| {
                RuntimeError::new(
                    ErrorKind::Type,
                    format!("each of the {what} must be a number, found {}", item.describe()),
                )
            })
        })
        .collect()
}

/// The optional arguments of a move: its timing, its monitors and its force control.
#[derive(Default)]
struct MoveOptions {
    profiles: Vec<Profile>,
    duration: Option<f64>,
    monitors: Vec<MonitorHandle>,
    force: Option<ForceControl>,
}

/// A profile `<speed, accel, decel>` from its three numbers, each above 0.
fn profile_from(numbers: &Value) -> Result<Profile, RuntimeError> {
    let v: Vec<f64> = numbers.as_agg().map(|a| a.iter().filter_map(Value::as_f64).collect()).unwrap_or_default();
    if v.len() != 3 || v.iter().any(|x| !(x.is_finite() && *x > 0.0)) {
        return Err(RuntimeError::new(
            ErrorKind::Value,
            format!("the profile's speed, acceleration and deceleration must be above 0, found {}", numbers.repr()),
        ));
    }
    Ok(Profile { speed: v[0], accel: v[1], decel: v[2] })
}

/// Whether a value is three numbers: a profile.
fn is_profile(value: &Value) -> bool {
    matches!(value, Value::Agg(agg) if agg.items().len() == 3 && agg.items().iter().all(Value::is_number))
}

/// The optional arguments of a move of `joint_count` joints, told apart by type, in any
/// order: a profile `<speed, accel, decel>` for every joint, or an aggregate of profiles, one
/// per joint; a number, the move's duration in seconds (AL's `WITH DURATION`); monitors
/// (one, or an aggregate of them); and a force control (`FORCE`), which makes it compliant.
fn move_options(name: &str, extra: &[Value], joint_count: usize) -> Result<MoveOptions, RuntimeError> {
    let mut options = MoveOptions::default();
    for (idx, arg) in extra.iter().enumerate() {
        let position = idx + 3;
        let profiles = match arg {
            Value::Monitor(handle) => {
                options.monitors.push(handle.clone());
                continue;
            }
            Value::Force(force) => {
                if options.force.is_some() {
                    return Err(RuntimeError::new(
                        ErrorKind::Value,
                        format!("{name} was given two force controls: give every axis to one FORCE"),
                    ));
                }
                options.force = Some(force.control.clone());
                continue;
            }
            Value::Agg(agg) if agg.items().iter().all(|i| matches!(i, Value::Monitor(_))) => {
                options.monitors.extend(agg.items().iter().filter_map(|i| match i {
                    Value::Monitor(h) => Some(h.clone()),
                    _ => None,
                }));
                continue;
            }
            _ if arg.is_number() => {
                let seconds = arg.as_f64().unwrap_or(f64::NAN);
                if options.duration.is_some() {
                    return Err(RuntimeError::new(ErrorKind::Value, format!("{name} was given two durations")));
                }
                if !(seconds.is_finite() && seconds > 0.0) {
                    return Err(RuntimeError::new(
                        ErrorKind::Value,
                        format!("the duration of a move must be above 0 s, found {}", arg.repr()),
                    ));
                }
                options.duration = Some(seconds);
                continue;
            }
            _ if is_profile(arg) => vec![profile_from(arg)?],
            Value::Agg(agg) if !agg.items().is_empty() && agg.items().iter().all(is_profile) => {
                if agg.items().len() != joint_count {
                    return Err(RuntimeError::new(
                        ErrorKind::Value,
                        format!(
                            "{name} moves {joint_count} joint{} but was given {} profile{}: give one for every joint, or one profile for all",
                            if joint_count == 1 { "" } else { "s" },
                            agg.items().len(),
                            if agg.items().len() == 1 { "" } else { "s" }
                        ),
                    ));
                }
                agg.items().iter().map(profile_from).collect::<Result<_, _>>()?
            }
            other => {
                return Err(RuntimeError::new(
                    ErrorKind::Type,
                    format!(
                        "argument {position} of {name} must be a profile <speed, accel, decel>, profiles (one per joint), a duration in seconds, monitors or a FORCE, found {}",
                        other.describe()
                    ),
                ));
            }
        };
        if !options.profiles.is_empty() {
            return Err(RuntimeError::new(ErrorKind::Value, format!("{name} was given two profiles")));
        }
        options.profiles = profiles;
    }
    Ok(options)
}

/// A move's arguments checked against the robot: the request and its monitors, or the
/// goals refused for a target outside travel (before any motion).
pub(super) enum Checked {
    Move(Box<MoveRequest>, Vec<MonitorHandle>),
    Refused(Vec<usize>, Vec<f64>, RuntimeError),
}

/// Checks `name`'s arguments `(joints, goals or deltas [, options])`.
pub(super) fn check_move(
    interp: &Interpreter,
    name: &str,
    args: &[Value],
    relative: bool,
) -> Result<Checked, RuntimeError> {
    let robot = robot_of(interp)?;
    let info = robot.info();
    let (joints, single) = joint_list(info, &args[0])?;
    let goals =
        goal_list(&args[1], joints.len(), single, if relative { "deltas" } else { "goals" }, ["joint", "joints"])?;
    let MoveOptions { profiles, duration, monitors, force } = move_options(name, &args[2..], joints.len())?;
    let current = robot.positions();
    let mut targets = Vec::with_capacity(joints.len());
    for (&joint, &goal) in joints.iter().zip(&goals) {
        let target = if relative { current.get(joint).copied().unwrap_or(0.0) + goal } else { goal };
        let spec = &info.joints[joint];
        if !target.is_finite() || target < spec.min - LIMIT_EPS || target > spec.max + LIMIT_EPS {
            let unit = spec.kind.unit();
            let error = RuntimeError::new(
                ErrorKind::Limit,
                format!(
                    "joint {} ({}) target {} {unit} is outside its travel {} to {} {unit}",
                    joint + 1,
                    spec.name,
                    crate::value::format_real(target),
                    crate::value::format_real(spec.min),
                    crate::value::format_real(spec.max),
                ),
            );
            return Ok(Checked::Refused(joints, goals, error));
        }
        targets.push(target.clamp(spec.min, spec.max));
    }
    let specs = monitors.iter().map(MonitorHandle::spec).collect();
    let request = MoveRequest {
        joints,
        targets,
        via: Vec::new(),
        profiles,
        duration,
        speed: interp.speed,
        monitors: specs,
        force,
    };
    Ok(Checked::Move(Box::new(request), monitors))
}

/// Tells the robot (its recorder) of a move refused before any motion; the error to raise.
pub(super) fn refuse(interp: &mut Interpreter, joints: &[usize], goals: &[f64], error: RuntimeError) -> RuntimeError {
    if let Some(robot) = interp.robot.as_deref_mut() {
        robot.move_refused(joints, goals, &error.message);
    }
    error
}

fn execute(interp: &mut Interpreter, args: Vec<Value>, relative: bool) -> R<Option<Value>> {
    let name = if relative { "DMOVE" } else { "MOVE" };
    match check_move(interp, name, &args, relative)? {
        Checked::Move(request, monitors) => run_move(interp, *request, &monitors),
        Checked::Refused(joints, goals, error) => Err(refuse(interp, &joints, &goals, error).into()),
    }
}

/// Runs a checked move with its monitors armed: alone, or beside the other branches of the
/// `COBEGIN` it is in. A trip is the monitor's, not an error.
pub(super) fn run_move(interp: &mut Interpreter, request: MoveRequest, monitors: &[MonitorHandle]) -> R<Option<Value>> {
    for monitor in monitors {
        monitor.arm();
    }
    let stop = interp.stop.clone();
    let outcome = if interp.link.is_some() {
        // A COBEGIN branch's move runs beside the other branches'.
        match interp.wait_in_branch(Wait::Move(Box::new(request))) {
            Some(Reply::Moved(outcome)) => outcome,
            Some(Reply::Refused(error)) => return Err(error.into()),
            Some(other) => return Err(interp.branch_stopped(&other).into()),
            None => return Err(RuntimeError::new(ErrorKind::Robot, "the move lost its COBEGIN").into()),
        }
    } else {
        let Some(robot) = interp.robot.as_deref_mut() else {
            return Err(RuntimeError::new(ErrorKind::NoRobot, "no robot is attached").into());
        };
        robot.execute_move(&request, &stop)
    };
    match outcome {
        Ok(MoveOutcome::Done) => Ok(None),
        Ok(MoveOutcome::Tripped(trip)) => {
            if let Some(monitor) = monitors.get(trip.monitor) {
                monitor.record_trip(trip);
            }
            Ok(None)
        }
        Err(fault) => Err(fault.into_runtime_error(&stop).into()),
    }
}

pub(crate) fn move_abs(interp: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    execute(interp, args, false)
}

pub(crate) fn move_rel(interp: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    execute(interp, args, true)
}

pub(crate) fn speed(interp: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    let Some(value) = args.first() else {
        return Ok(Some(Value::Real(interp.speed)));
    };
    match value.as_f64() {
        Some(f) if f > 0.0 && f <= 1.0 => {
            interp.speed = f;
            Ok(None)
        }
        Some(_) => Err(RuntimeError::new(
            ErrorKind::Value,
            format!("SPEED needs a fraction above 0 and at most 1, found {}", value.repr()),
        )
        .into()),
        None => Err(super::arg_type_error("SPEED", 1, "a number", value).into()),
    }
}

pub(crate) fn qposition(interp: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    let robot = robot_of(interp)?;
    let positions = robot.positions();
    let Some(which) = args.first() else {
        return Ok(Some(Value::reals(positions)));
    };
    let (joints, single) = joint_list(robot.info(), which)?;
    let values: Vec<f64> = joints.iter().map(|&j| positions.get(j).copied().unwrap_or(0.0)).collect();
    Ok(Some(if single { Value::Real(values[0]) } else { Value::reals(values) }))
}

pub(crate) fn qframe(interp: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    let robot = robot_of(interp)?;
    let arm = arm_argument(robot.info(), "QFRAME", 1, args.first())?;
    Ok(Some(frame_value(&robot.tool_frame(arm))))
}

/// `ARMJOINTS([arm])`: the joint numbers that place an arm's tool.
pub(crate) fn arm_joints(interp: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    let info = robot_of(interp)?.info();
    let arm = arm_argument(info, "ARMJOINTS", 1, args.first())?;
    let joints = info.arms.get(arm).map_or(&[][..], |a| &a.tool_joints[..]);
    Ok(Some(Value::agg(joints.iter().map(|&j| Value::Int(j as i64 + 1)).collect())?))
}

/// The arm (0-based) an optional argument numbers: 1 by default, else 1 to the robot's arms.
pub(super) fn arm_argument(
    info: &RobotInfo,
    function: &str,
    position: usize,
    arg: Option<&Value>,
) -> Result<usize, RuntimeError> {
    let Some(value) = arg else { return Ok(0) };
    let arms = info.arms.len().max(1);
    match value.as_f64() {
        Some(n) if n.fract() == 0.0 && n >= 1.0 && n <= arms as f64 => Ok(n as usize - 1),
        Some(_) => {
            let has = if arms == 1 { "one arm, arm 1".to_string() } else { format!("arms 1 to {arms}") };
            Err(RuntimeError::new(
                ErrorKind::Value,
                format!("{function} argument {position}: the robot has {has}, found {}", value.repr()),
            ))
        }
        None => Err(super::arg_type_error(function, position, "an arm number", value)),
    }
}

pub(crate) fn locate(interp: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    let Value::Str(name) = &args[0] else {
        return Err(super::arg_type_error("LOCATE", 1, "an object's name (a string)", &args[0]).into());
    };
    match robot_of(interp)?.locate(name) {
        Ok(frame) => Ok(Some(frame_value(&frame))),
        Err(fault) => Err(fault.into_runtime_error(&interp.stop).into()),
    }
}

pub(crate) fn joints(interp: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    let frame_arg = &args[0];
    let Some(frame) = frame_of(frame_arg) else {
        return Err(super::arg_type_error("JOINTS", 1, "a frame <<x, y, z>, rotation matrix>", frame_arg).into());
    };
    let robot = robot_of(interp)?;
    let arm = arm_argument(robot.info(), "JOINTS", 2, args.get(1))?;
    match robot.solve(arm, &frame) {
        Ok(values) => Ok(Some(Value::reals(values))),
        Err(fault) => Err(fault.into_runtime_error(&interp.stop).into()),
    }
}

pub(crate) fn delay(interp: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    let seconds = match args[0].as_f64() {
        Some(s) if s.is_finite() && s >= 0.0 => s,
        Some(_) => {
            return Err(RuntimeError::new(
                ErrorKind::Value,
                format!("DELAY needs 0 or more seconds, found {}", args[0].repr()),
            )
            .into());
        }
        None => {
            return Err(super::arg_type_error("DELAY", 1, "a number of seconds", &args[0]).into());
        }
    };
    let stop = interp.stop.clone();
    if interp.robot.is_none() {
        return Err(RuntimeError::new(ErrorKind::NoRobot, "no robot is attached").into());
    }
    if interp.link.is_some() {
        return match interp.wait_in_branch(Wait::Delay(seconds)) {
            Some(Reply::Delayed) => Ok(None),
            Some(Reply::Refused(error)) => Err(error.into()),
            Some(other) => Err(interp.branch_stopped(&other).into()),
            None => Err(RuntimeError::new(ErrorKind::Robot, "DELAY lost its COBEGIN").into()),
        };
    }
    if let Some(robot) = interp.robot.as_deref_mut() {
        robot.delay(seconds, &stop).map_err(|fault| fault.into_runtime_error(&stop))?;
    }
    Ok(None)
}

/// Sensor indices from a name (`SLP` is bound to `'SLP'`) or an aggregate of names.
fn sensor_list(info: &RobotInfo, value: &Value, name: &str) -> Result<(Vec<usize>, bool), RuntimeError> {
    let one = |v: &Value| -> Result<usize, RuntimeError> {
        let Value::Str(sensor) = v else {
            return Err(RuntimeError::new(
                ErrorKind::Type,
                format!("{name} takes sensor names (like SLP or 'SLP'), found {}", v.describe()),
            ));
        };
        info.sensors.iter().position(|s| s.name.eq_ignore_ascii_case(sensor)).ok_or_else(|| {
            let known: Vec<&str> = info.sensors.iter().map(|s| s.name.as_str()).collect();
            RuntimeError::new(
                ErrorKind::Value,
                format!("there is no sensor {sensor}; the robot has {}", known.join(" ")),
            )
        })
    };
    match value {
        Value::Agg(agg) => {
            if agg.items().is_empty() {
                return Err(RuntimeError::new(ErrorKind::Value, format!("{name} was given no sensors")));
            }
            Ok((agg.items().iter().map(one).collect::<Result<_, _>>()?, false))
        }
        single => Ok((vec![one(single)?], true)),
    }
}

pub(crate) fn sensor(interp: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    let robot = robot_of(interp)?;
    let (sensors, single) = sensor_list(robot.info(), &args[0], "SENSOR")?;
    let readings: Vec<f64> = sensors.iter().map(|&s| robot.read_sensor(s)).collect();
    Ok(Some(if single { Value::Real(readings[0]) } else { Value::reals(readings) }))
}

pub(crate) fn monitor(interp: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    let robot = robot_of(interp)?;
    let info = robot.info();
    let (sensors, _) = sensor_list(info, &args[0], "MONITOR")?;
    let test = match args[1].as_f64() {
        Some(1.0) => MonitorTest::Outside,
        Some(2.0) => MonitorTest::Inside,
        _ => {
            return Err(RuntimeError::new(
                ErrorKind::Value,
                format!("the test of MONITOR is 1 (OUTSIDE) or 2 (INSIDE), found {}", args[1].repr()),
            )
            .into());
        }
    };
    let (Some(low), Some(high)) = (args[2].as_f64(), args[3].as_f64()) else {
        let bad = if args[2].is_number() { &args[3] } else { &args[2] };
        return Err(RuntimeError::new(
            ErrorKind::Type,
            format!("the limits of MONITOR must be numbers, found {}", bad.describe()),
        )
        .into());
    };
    if low > high {
        return Err(RuntimeError::new(
            ErrorKind::Value,
            format!(
                "the first limit of MONITOR must not exceed the second, found {} and {}",
                args[2].repr(),
                args[3].repr()
            ),
        )
        .into());
    }
    let names = sensors.iter().map(|&s| info.sensors[s].name.clone()).collect();
    Ok(Some(Value::Monitor(MonitorHandle::new(MonitorSpec { sensors, test, low, high }, names))))
}

fn monitor_arg<'a>(name: &str, value: &'a Value) -> Result<&'a MonitorHandle, RuntimeError> {
    match value {
        Value::Monitor(handle) => Ok(handle),
        other => Err(super::arg_type_error(name, 1, "a monitor (made by MONITOR)", other)),
    }
}

pub(crate) fn qmonitor(_: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    Ok(Some(Value::bool(monitor_arg("QMONITOR", &args[0])?.tripped())))
}

pub(crate) fn qtrip(interp: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    let handle = monitor_arg("QTRIP", &args[0])?;
    let Some(trip) = handle.last_trip() else {
        return Ok(Some(Value::empty_agg()));
    };
    let info = robot_of(interp)?.info();
    let sensor = info.sensors.get(trip.sensor).map_or("?", |s| s.name.as_str());
    let value = Value::agg(vec![
        Value::str(sensor),
        Value::Real(trip.value),
        Value::Real(trip.time),
        Value::reals(trip.positions.iter().copied()),
    ])?;
    Ok(Some(value))
}

/// The compliance of one axis from `<stiffness, damping>` or `<stiffness, damping, speed>`.
fn compliance_from(value: &Value) -> Option<Result<Compliance, RuntimeError>> {
    let items = value.as_agg()?;
    if !(2..=3).contains(&items.len()) || !items.iter().all(Value::is_number) {
        return None;
    }
    let v: Vec<f64> = items.iter().filter_map(Value::as_f64).collect();
    let bad = |what: &str| {
        Some(Err(RuntimeError::new(
            ErrorKind::Value,
            format!("the compliance <stiffness, damping [, speed]> needs {what}, found {}", value.repr()),
        )))
    };
    if !(v[0].is_finite() && v[0] >= 0.0) {
        return bad("a stiffness of 0 or more");
    }
    if !(v[1].is_finite() && v[1] > 0.0) {
        return bad("a damping above 0");
    }
    if v.len() == 3 && !(v[2].is_finite() && v[2] > 0.0) {
        return bad("a speed above 0");
    }
    Some(Ok(Compliance { stiffness: v[0], damping: v[1], speed: v.get(2).copied() }))
}

/// `FORCE(axes, setpoints [, frame] [, compliance])`: a force control for a compliant move.
pub(crate) fn force(interp: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    let robot = robot_of(interp)?;
    let info = robot.info();
    let (sensors, single) = sensor_list(info, &args[0], "FORCE")?;
    for (i, &sensor) in sensors.iter().enumerate() {
        if sensors[..i].contains(&sensor) {
            let error = format!("FORCE was given {} twice", info.sensors[sensor].name);
            return Err(RuntimeError::new(ErrorKind::Value, error).into());
        }
        if info.sensors[sensor].wrist.is_none() {
            let axes: Vec<&str> = info.sensors.iter().filter(|s| s.wrist.is_some()).map(|s| s.name.as_str()).collect();
            let error = if axes.is_empty() {
                format!("FORCE controls the wrist's force and torque axes, and {} has no wrist sensor", info.name)
            } else {
                format!(
                    "FORCE controls the wrist's force and torque axes ({}); {} is not one of them",
                    axes.join(" "),
                    info.sensors[sensor].name
                )
            };
            return Err(RuntimeError::new(ErrorKind::Value, error).into());
        }
    }
    let setpoints = goal_list(&args[1], sensors.len(), single, "set-points", ["axis", "axes"])?;
    if let Some(bad) = setpoints.iter().find(|v| !v.is_finite()) {
        let error = format!("a set-point of FORCE must be a finite number (ozf, ozf*in), found {bad}");
        return Err(RuntimeError::new(ErrorKind::Value, error).into());
    }
    let mut frame = None;
    let mut compliance = Vec::new();
    for (idx, arg) in args.iter().enumerate().skip(2) {
        let position = idx + 1;
        if let Some(f) = frame_of(arg) {
            if frame.replace(f).is_some() {
                return Err(RuntimeError::new(ErrorKind::Value, "FORCE was given two force frames").into());
            }
            continue;
        }
        let parsed = match compliance_from(arg) {
            Some(one) => vec![one?],
            None => match arg.as_agg() {
                Some(items) if !items.is_empty() && items.iter().all(|i| compliance_from(i).is_some()) => {
                    if items.len() != sensors.len() {
                        let error = format!(
                            "FORCE has {} ax{} but was given {} compliances: give one for every axis, or one for all",
                            sensors.len(),
                            if sensors.len() == 1 { "is" } else { "es" },
                            items.len()
                        );
                        return Err(RuntimeError::new(ErrorKind::Value, error).into());
                    }
                    items.iter().filter_map(compliance_from).collect::<Result<_, _>>()?
                }
                _ => {
                    return Err(super::arg_type_error(
                        "FORCE",
                        position,
                        "a force frame <<x, y, z>, rotation> or a compliance <stiffness, damping [, speed]>",
                        arg,
                    )
                    .into());
                }
            },
        };
        if !compliance.is_empty() {
            return Err(RuntimeError::new(ErrorKind::Value, "FORCE was given two compliances").into());
        }
        compliance = parsed;
    }
    let names = sensors.iter().map(|&s| info.sensors[s].name.clone()).collect();
    let control = ForceControl { sensors, setpoints, frame, compliance };
    Ok(Some(Value::Force(Arc::new(ForceValue { control, names }))))
}

/// A frame's name: a string that is not empty.
fn frame_name<'a>(function: &str, n: usize, value: &'a Value) -> Result<&'a str, RuntimeError> {
    match value {
        Value::Str(name) if !name.trim().is_empty() => Ok(name.as_str()),
        other => Err(super::arg_type_error(function, n, "a frame's name (a string)", other)),
    }
}

/// `AFFIX(name, to, offset)`: attaches a named frame to an object, the hand or the tool.
pub(crate) fn affix(interp: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    let name = frame_name("AFFIX", 1, &args[0])?;
    let Value::Str(to) = &args[1] else {
        return Err(super::arg_type_error("AFFIX", 2, "an object's name, 'HAND' or 'TOOL' (a string)", &args[1]).into());
    };
    let Some(offset) = frame_of(&args[2]) else {
        return Err(super::arg_type_error("AFFIX", 3, "a frame <<x, y, z>, rotation> (its offset)", &args[2]).into());
    };
    let stop = interp.stop.clone();
    let Some(robot) = interp.robot.as_deref_mut() else {
        return Err(RuntimeError::new(ErrorKind::NoRobot, "no robot is attached").into());
    };
    robot.affix(name, to, &offset).map_err(|fault| fault.into_runtime_error(&stop))?;
    Ok(None)
}

/// `UNFIX(name)`: detaches an affixed frame.
pub(crate) fn unfix(interp: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    let name = frame_name("UNFIX", 1, &args[0])?;
    let stop = interp.stop.clone();
    let Some(robot) = interp.robot.as_deref_mut() else {
        return Err(RuntimeError::new(ErrorKind::NoRobot, "no robot is attached").into());
    };
    robot.unfix(name).map_err(|fault| fault.into_runtime_error(&stop))?;
    Ok(None)
}

fn where_is(interp: &Interpreter, function: &str, value: &Value) -> Result<Affixed, RuntimeError> {
    let name = frame_name(function, 1, value)?;
    robot_of(interp)?.where_frame(name).map_err(|fault| fault.into_runtime_error(&interp.stop))
}

/// `WHERE(name)`: an affixed frame now.
pub(crate) fn where_frame(interp: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    Ok(Some(frame_value(&where_is(interp, "WHERE", &args[0])?.frame)))
}

/// `MOVETO(what, goal [, options])`: moves the arm so that the affixed frame `what`, which
/// moves with the hand, arrives at `goal` (a frame, or another affixed frame's name).
pub(crate) fn move_to(interp: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    let name = frame_name("MOVETO", 1, &args[0])?.to_string();
    let what = where_is(interp, "MOVETO", &args[0])?;
    if !what.with_hand {
        let error = format!(
            "'{name}' is affixed to {}, which the hand does not hold: moving the arm does not move it",
            what.to
        );
        return Err(RuntimeError::new(ErrorKind::Value, error).into());
    }
    let goal = match &args[1] {
        Value::Str(_) => where_is(interp, "MOVETO", &args[1])?.frame,
        other => frame_of(other).ok_or_else(|| {
            super::arg_type_error("MOVETO", 2, "a frame <<x, y, z>, rotation> or an affixed frame's name", other)
        })?,
    };
    let robot = robot_of(interp)?;
    let tool = robot.tool_frame(what.arm);
    // The frame in the tool's: it stays so as the arm moves; the tool goes where that puts it.
    let held_rotation = tool.rotation.transpose() * what.frame.rotation;
    let held_position = tool.rotation.transpose() * (what.frame.position - tool.position);
    let rotation = goal.rotation * held_rotation.transpose();
    let position = goal.position - rotation * held_position;
    let target = crate::robot::Frame { position, rotation };
    let joints = robot.solve(what.arm, &target).map_err(|fault| fault.into_runtime_error(&interp.stop))?;
    let numbers = robot.info().arms.get(what.arm).map_or(&[][..], |a| &a.tool_joints[..]);
    let mut move_args =
        vec![Value::agg(numbers.iter().map(|&j| Value::Int(j as i64 + 1)).collect())?, Value::reals(joints)];
    move_args.extend(args.into_iter().skip(2));
    execute(interp, move_args, false)
}
