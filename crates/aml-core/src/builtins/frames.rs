//! Frames and vectors: `EULERROT`, `DOT` in all its forms, `INVERSE`, `CROSS`, `NORM`.
//!
//! A frame is the aggregate `<<x, y, z>, <<r11, r12, r13>, <r21, r22, r23>, <r31, r32, r33>>>`:
//! a position and a rotation matrix given by rows. The arithmetic is done in nalgebra; these
//! functions only convert between aggregates and its types.

use super::math::{cos_deg, sin_deg};
use super::two_args as two;
use crate::diagnostics::{ErrorKind, RuntimeError};
use crate::eval::Interpreter;
use crate::eval::exec::R;
use crate::robot::Frame;
use crate::value::Value;
use nalgebra::{DMatrix, Matrix3, Vector3};

/// The numbers of a flat aggregate of numbers.
pub(crate) fn numbers_of(value: &Value) -> Option<Vec<f64>> {
    value.as_agg()?.iter().map(Value::as_f64).collect()
}

/// A 3-vector `<x, y, z>`.
pub(crate) fn vector3_of(value: &Value) -> Option<Vector3<f64>> {
    match value.as_agg()? {
        [x, y, z] => Some(Vector3::new(x.as_f64()?, y.as_f64()?, z.as_f64()?)),
        _ => None,
    }
}

/// A matrix given by rows of numbers, all of the same length (at least one row).
fn rows_of(value: &Value) -> Option<Vec<Vec<f64>>> {
    let rows: Vec<Vec<f64>> = value.as_agg()?.iter().map(numbers_of).collect::<Option<_>>()?;
    let width = rows.first()?.len();
    (width > 0 && rows.iter().all(|r| r.len() == width)).then_some(rows)
}

fn matrix3_of(value: &Value) -> Option<Matrix3<f64>> {
    let rows = rows_of(value)?;
    if rows.len() != 3 || rows[0].len() != 3 {
        return None;
    }
    Some(Matrix3::from_fn(|r, c| rows[r][c]))
}

/// A frame aggregate.
pub fn frame_of(value: &Value) -> Option<Frame> {
    match value.as_agg()? {
        [position, rotation] => Some(Frame { position: vector3_of(position)?, rotation: matrix3_of(rotation)? }),
        _ => None,
    }
}

/// A 3-vector as an aggregate of reals.
pub fn vector3_value(v: &Vector3<f64>) -> Value {
    Value::reals([v.x, v.y, v.z])
}

/// A 3×3 matrix as an aggregate of rows.
pub fn matrix3_value(m: &Matrix3<f64>) -> Value {
    let rows = (0..3).map(|r| Value::reals([m[(r, 0)], m[(r, 1)], m[(r, 2)]]));
    Value::agg_of_depth(2, rows)
}

/// A frame as an aggregate.
pub fn frame_value(frame: &Frame) -> Value {
    Value::agg(vec![vector3_value(&frame.position), matrix3_value(&frame.rotation)])
        .unwrap_or_else(|_| Value::empty_agg())
}

fn rows_value(rows: &DMatrix<f64>) -> Value {
    let items = (0..rows.nrows()).map(|r| Value::reals((0..rows.ncols()).map(|c| rows[(r, c)]))).collect();
    Value::agg(items).unwrap_or_else(|_| Value::empty_agg())
}

/// `EULERROT(<rx, ry, rz>)`: Rz(rz) · Ry(ry) · Rx(rx), angles in degrees.
pub fn euler_rotation(rx: f64, ry: f64, rz: f64) -> Matrix3<f64> {
    let (sx, cx) = (sin_deg(rx), cos_deg(rx));
    let (sy, cy) = (sin_deg(ry), cos_deg(ry));
    let (sz, cz) = (sin_deg(rz), cos_deg(rz));
    let rot_x = Matrix3::new(1.0, 0.0, 0.0, 0.0, cx, -sx, 0.0, sx, cx);
    let rot_y = Matrix3::new(cy, 0.0, sy, 0.0, 1.0, 0.0, -sy, 0.0, cy);
    let rot_z = Matrix3::new(cz, -sz, 0.0, sz, cz, 0.0, 0.0, 0.0, 1.0);
    rot_z * rot_y * rot_x
}

fn shape_error(message: String) -> Box<crate::eval::exec::Exc> {
    RuntimeError::new(ErrorKind::Shape, message).into()
}

fn type_error(message: String) -> Box<crate::eval::exec::Exc> {
    RuntimeError::new(ErrorKind::Type, message).into()
}

pub(crate) fn eulerrot(_: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    let angles = args.first().cloned().unwrap_or(Value::Int(0));
    let Some(v) = vector3_of(&angles) else {
        return Err(type_error(format!("EULERROT needs <rx, ry, rz> in degrees, found {}", angles.describe())));
    };
    Ok(Some(matrix3_value(&euler_rotation(v.x, v.y, v.z))))
}

/// The matrix product `a b`, a block of `a`'s rows at a time so that a stop (Ctrl-C, the
/// time limit) acts during a large one (3000 x 3000 took 4.9 s, past a 3 s limit).
fn product_watched(a: &DMatrix<f64>, b: &DMatrix<f64>) -> Result<DMatrix<f64>, RuntimeError> {
    // About a million multiply-adds a block.
    let per_row = (a.ncols() * b.ncols()).max(1);
    let rows = (1_000_000 / per_row).clamp(1, a.nrows().max(1));
    let mut product = DMatrix::zeros(a.nrows(), b.ncols());
    let mut start = 0;
    while start < a.nrows() {
        let n = rows.min(a.nrows() - start);
        crate::eval::watch::work((n * per_row) as u64)?;
        product.rows_mut(start, n).copy_from(&(a.rows(start, n) * b));
        start += n;
    }
    Ok(product)
}

pub(crate) fn dot(_: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    let (a, b) = two(args);
    if let Some(fa) = frame_of(&a) {
        if let Some(fb) = frame_of(&b) {
            let composed =
                Frame { position: fa.rotation * fb.position + fa.position, rotation: fa.rotation * fb.rotation };
            return Ok(Some(frame_value(&composed)));
        }
        if let Some(v) = vector3_of(&b) {
            return Ok(Some(vector3_value(&(fa.rotation * v + fa.position))));
        }
        return Err(type_error(format!("DOT of a frame needs a frame or a point <x, y, z>, found {}", b.describe())));
    }
    if let Some(rows_a) = rows_of(&a) {
        let ma = DMatrix::from_fn(rows_a.len(), rows_a[0].len(), |r, c| rows_a[r][c]);
        if let Some(rows_b) = rows_of(&b) {
            let mb = DMatrix::from_fn(rows_b.len(), rows_b[0].len(), |r, c| rows_b[r][c]);
            if ma.ncols() != mb.nrows() {
                return Err(shape_error(format!(
                    "DOT of matrices {} and {}: the columns of the first must match the rows of the second",
                    a.shape(),
                    b.shape()
                )));
            }
            return Ok(Some(rows_value(&product_watched(&ma, &mb)?)));
        }
        if let Some(v) = numbers_of(&b) {
            if ma.ncols() != v.len() {
                return Err(shape_error(format!(
                    "DOT of a matrix {} and a vector {}: the lengths do not match",
                    a.shape(),
                    b.shape()
                )));
            }
            let product = ma * nalgebra::DVector::from_vec(v);
            return Ok(Some(Value::reals(product.iter().copied())));
        }
        return Err(type_error(format!("DOT of a matrix needs a matrix or a vector, found {}", b.describe())));
    }
    if let Some(u) = numbers_of(&a) {
        if let Some(v) = numbers_of(&b) {
            if u.len() != v.len() {
                return Err(shape_error(format!(
                    "DOT of vectors {} and {}: the lengths do not match",
                    a.shape(),
                    b.shape()
                )));
            }
            return Ok(Some(Value::Real(u.iter().zip(&v).map(|(x, y)| x * y).sum())));
        }
        if let Some(rows_b) = rows_of(&b) {
            if rows_b.len() != u.len() {
                return Err(shape_error(format!(
                    "DOT of a vector {} and a matrix {}: the lengths do not match",
                    a.shape(),
                    b.shape()
                )));
            }
            let width = rows_b[0].len();
            let product = (0..width).map(|c| u.iter().zip(&rows_b).map(|(x, row)| x * row[c]).sum::<f64>());
            return Ok(Some(Value::reals(product)));
        }
        return Err(type_error(format!("DOT of a vector needs a vector or a matrix, found {}", b.describe())));
    }
    Err(type_error(format!("DOT takes frames, matrices or vectors, found {} and {}", a.describe(), b.describe())))
}

pub(crate) fn inverse(_: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    let value = args.into_iter().next().unwrap_or(Value::Int(0));
    if let Some(frame) = frame_of(&value) {
        let rotation = frame.rotation;
        // A rotation's inverse is its transpose, exactly; anything else needs a real inverse.
        let inverse_rotation = if (rotation * rotation.transpose() - Matrix3::identity()).abs().max() < 1e-9 {
            rotation.transpose()
        } else {
            rotation
                .try_inverse()
                .ok_or_else(|| RuntimeError::new(ErrorKind::Arith, "the frame's matrix is singular"))?
        };
        let inverted = Frame { position: -(inverse_rotation * frame.position), rotation: inverse_rotation };
        return Ok(Some(frame_value(&inverted)));
    }
    if let Some(rows) = rows_of(&value)
        && rows.len() == rows[0].len()
    {
        let m = DMatrix::from_fn(rows.len(), rows.len(), |r, c| rows[r][c]);
        let inv = m.try_inverse().ok_or_else(|| RuntimeError::new(ErrorKind::Arith, "the matrix is singular"))?;
        return Ok(Some(rows_value(&inv)));
    }
    Err(type_error(format!("INVERSE needs a frame or a square matrix, found {}", value.describe())))
}

pub(crate) fn cross(_: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    let (a, b) = two(args);
    match (vector3_of(&a), vector3_of(&b)) {
        (Some(u), Some(v)) => Ok(Some(vector3_value(&u.cross(&v)))),
        _ => Err(type_error(format!("CROSS needs two vectors <x, y, z>, found {} and {}", a.describe(), b.describe()))),
    }
}

pub(crate) fn norm(_: &mut Interpreter, args: Vec<Value>) -> R<Option<Value>> {
    let value = args.into_iter().next().unwrap_or(Value::Int(0));
    match numbers_of(&value) {
        Some(v) => Ok(Some(Value::Real(v.iter().map(|x| x * x).sum::<f64>().sqrt()))),
        None => Err(type_error(format!("NORM needs a vector of numbers, found {}", value.describe()))),
    }
}
