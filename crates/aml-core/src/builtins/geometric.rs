//! Geometric planning in the world the robot models (issue 21): `FREEMOVE`, a move planned
//! clear of every object and every other arm, run as one move through the path's corners,
//! and `FREEPATH`, the path it would take; `GRASPS`, the ways a hand can hold an object;
//! `OBJECTS` and `BOUNDS`, what the world holds and where (the prelude's `PICKUP` and
//! `PLACE` stand on them).

use super::frames::frame_value;
use super::robot::{Checked, check_move, refuse, robot_of, run_move};
use crate::diagnostics::{ErrorKind, RuntimeError};
use crate::eval::Interpreter;
use crate::eval::exec::R;
use crate::robot::{MonitorHandle, MoveRequest};
use crate::value::Value;

/// The checked move of `name`'s arguments, with the path planned for it (`via`), or the
/// error to raise.
fn planned(
    interp: &mut Interpreter,
    name: &str,
    args: &[Value],
) -> Result<(MoveRequest, Vec<MonitorHandle>), RuntimeError> {
    let (mut request, monitors) = match check_move(interp, name, args, false)? {
        Checked::Move(request, monitors) => (*request, monitors),
        Checked::Refused(joints, goals, error) => return Err(refuse(interp, &joints, &goals, error)),
    };
    if request.duration.is_some() {
        return Err(RuntimeError::new(
            ErrorKind::Value,
            format!(
                "{name} takes no duration: how long its path is is known only once it is planned (set SPEED or give a profile)"
            ),
        ));
    }
    if request.force.is_some() {
        return Err(RuntimeError::new(
            ErrorKind::Value,
            format!("{name} cannot be compliant: a FORCE lets the arm leave the path planned clear of the world"),
        ));
    }
    let stop = interp.stop.clone();
    let Some(robot) = interp.robot.as_deref_mut() else {
        return Err(RuntimeError::new(ErrorKind::NoRobot, "no robot is attached"));
    };
    request.via = robot.plan_path(&request.joints, &request.targets, &stop).map_err(|f| f.into_runtime_error(&stop))?;
    Ok((request, monitors))
}

/// `FREEMOVE(joints, goals [, profile] [, monitors])`: MOVE's arguments, without a duration
/// (the path's length is not known until it is planned) or a force control (a compliant move
/// leaves its path by design). The robot plans the path; the move runs through its corners
/// under the monitors and the protective stop.
pub(crate) fn freemove(interp: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    let (request, monitors) = planned(interp, "FREEMOVE", &args)?;
    run_move(interp, request, &monitors)
}

/// `FREEPATH(joints, goals)`: the path `FREEMOVE` would take, without moving: the joints'
/// values at its corners, from where they are to the goals.
pub(crate) fn freepath(interp: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    let (request, _) = planned(interp, "FREEPATH", &args)?;
    let positions = interp.robot.as_deref().map(|r| r.positions()).unwrap_or_default();
    let start: Vec<f64> = request.joints.iter().map(|&j| positions.get(j).copied().unwrap_or(0.0)).collect();
    let mut corners = vec![Value::reals(start)];
    corners.extend(request.via.into_iter().map(Value::reals));
    corners.push(Value::reals(request.targets));
    Ok(Some(Value::agg(corners)?))
}

/// `GRASPS(name [, arm])`: the ways arm `arm`'s hand can grasp the object `name` where it
/// stands, best first: each `<frame, opening, score, approach>`, the tool frame at the grasp,
/// the fingers' opening there (in), its score (0 to 1) and how far back along the approach
/// (in) a move onto it starts clear of the object.
pub(crate) fn grasps(interp: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    let Value::Str(name) = &args[0] else {
        return Err(super::arg_type_error("GRASPS", 1, "an object's name (a string)", &args[0]).into());
    };
    let robot = robot_of(interp)?;
    let arm = super::robot::arm_argument(robot.info(), "GRASPS", 2, args.get(1))?;
    let stop = interp.stop.clone();
    let found = robot.grasps(arm, name).map_err(|f| f.into_runtime_error(&stop))?;
    let items = found
        .iter()
        .map(|g| {
            Value::agg(vec![
                frame_value(&g.frame),
                Value::Real(g.opening),
                Value::Real(g.score),
                Value::Real(g.approach),
            ])
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Some(Value::agg(items)?))
}

/// `OBJECTS(['FREE' | 'FIXED'])`: the names of the world's objects (in the world file's
/// order), or of those free to move (that a hand can take), or fixed to the world.
pub(crate) fn objects(interp: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    let which = match args.first() {
        None => None,
        Some(Value::Str(s)) if s.eq_ignore_ascii_case("FREE") => Some(false),
        Some(Value::Str(s)) if s.eq_ignore_ascii_case("FIXED") => Some(true),
        Some(other) => {
            return Err(RuntimeError::new(
                ErrorKind::Value,
                format!("OBJECTS takes 'FREE' or 'FIXED', or nothing, found {}", other.repr()),
            )
            .into());
        }
    };
    let robot = robot_of(interp)?;
    let names = robot
        .objects()
        .into_iter()
        .filter(|(_, fixed)| which.is_none_or(|w| w == *fixed))
        .map(|(name, _)| Value::Str(name.into()))
        .collect();
    Ok(Some(Value::agg(names)?))
}

/// `BOUNDS(name)`: the box round the object where it stands now, `<least, greatest>`
/// corners (in).
pub(crate) fn bounds(interp: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    let Value::Str(name) = &args[0] else {
        return Err(super::arg_type_error("BOUNDS", 1, "an object's name (a string)", &args[0]).into());
    };
    let robot = robot_of(interp)?;
    let (low, high) = robot.bounds(name).map_err(|f| f.into_runtime_error(&interp.stop))?;
    Ok(Some(Value::agg(vec![Value::reals(low.iter().copied()), Value::reals(high.iter().copied())])?))
}
