//! `aml.FreeSpace`: the free space of some of a shell's joints in its world as it is now
//! (what `FREEMOVE` plans in), for a Python user who wants to test configurations or plan a
//! path without moving, and for the benchmark, which gives OMPL the same clearance test.

use crate::errors::aml_error;
use crate::shell::Shell;
use aml_core::robot::{RobotFault, StopFlag};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// The free space of ``joints`` (numbers from 1, or names) of ``shell``'s robot, the other
/// joints standing where they are, in the world as it is when it is made: their travel
/// (``lower``, ``upper``), how far a unit of each can move a point of the arm (``weights``:
/// inches per inch or per degree) and the clearance test ``FREEMOVE`` plans with (the arm,
/// what its hand holds and the other arm kept more than ``margin`` inches from the world).
/// It does not follow the shell: make another after the world has changed.
#[pyclass(module = "aml", name = "FreeSpace", frozen)]
pub struct FreeSpace {
    inner: aml_sim::FreeSpace,
    names: Vec<String>,
}

fn fault(py: Python<'_>, fault: RobotFault) -> PyErr {
    match fault {
        RobotFault::NoPath(message) => aml_error(py, "NoPathError", message),
        RobotFault::Stopped => pyo3::exceptions::PyKeyboardInterrupt::new_err("planning was interrupted"),
        other => PyValueError::new_err(other.to_string()),
    }
}

#[pymethods]
impl FreeSpace {
    #[new]
    fn new(py: Python<'_>, shell: &Bound<'_, Shell>, joints: Vec<Bound<'_, PyAny>>) -> PyResult<FreeSpace> {
        let shell = shell.get();
        let names = shell.joint_names();
        let mut indices = Vec::with_capacity(joints.len());
        for joint in &joints {
            let index = if let Ok(number) = joint.extract::<i64>() {
                usize::try_from(number).ok().filter(|n| (1..=names.len()).contains(n)).map(|n| n - 1).ok_or_else(
                    || {
                        PyValueError::new_err(format!(
                            "there is no joint {number}: the robot has joints 1 to {}",
                            names.len()
                        ))
                    },
                )?
            } else if let Ok(name) = joint.extract::<String>() {
                names
                    .iter()
                    .position(|n| n.eq_ignore_ascii_case(&name))
                    .ok_or_else(|| PyValueError::new_err(format!("there is no joint named {name:?}")))?
            } else {
                return Err(PyTypeError::new_err(format!(
                    "a joint is a number from 1 or a name, found {}",
                    joint.get_type().name()?
                )));
            };
            indices.push(index);
        }
        let robot = shell.sim_robot(py)?;
        let inner = py.detach(|| robot.lock().free_space(&indices)).map_err(|e| fault(py, e))?;
        let names = indices.iter().map(|&i| names[i].clone()).collect();
        Ok(FreeSpace { inner, names })
    }

    /// Whether these values of the joints keep the robot farther than the margin from the
    /// world.
    fn clear(&self, py: Python<'_>, q: Vec<f64>) -> PyResult<bool> {
        self.inner.clear(&q).map_err(|e| fault(py, e))
    }

    /// How far (in) the robot at these values of the joints is from the world, up to 4 in
    /// (anything farther counts as 4); 0 when it touches.
    fn distance(&self, py: Python<'_>, q: Vec<f64>) -> PyResult<f64> {
        self.inner.distance_in(&q).map_err(|e| fault(py, e))
    }

    /// The closest pair within the margin at these values, ``(inches, moving, still)``
    /// (a link or a part held; an object or another arm's link), or ``None`` when clear.
    fn nearest(&self, py: Python<'_>, q: Vec<f64>) -> PyResult<Option<(f64, String, String)>> {
        self.inner.nearest(&q).map_err(|e| fault(py, e))
    }

    /// FREEMOVE's path from where the joints stand (or from ``start``) to ``goal``, without
    /// moving: a dict of ``path`` (the corners, start and goal included, as tuples),
    /// ``samples`` and ``checks`` (the planner's random samples and clearance tests).
    /// Raises ``aml.errors.NoPathError`` when there is none within the planning limit.
    #[pyo3(signature = (goal, *, start = None))]
    fn plan<'py>(&self, py: Python<'py>, goal: Vec<f64>, start: Option<Vec<f64>>) -> PyResult<Bound<'py, PyDict>> {
        let stop = StopFlag::default();
        let start = start.unwrap_or_else(|| self.inner.start());
        let planned = py.detach(|| self.inner.plan_from(&start, &goal, &stop)).map_err(|e| fault(py, e))?;
        let mut path = vec![start];
        path.extend(planned.via);
        path.push(goal);
        let dict = PyDict::new(py);
        let corners: Vec<Bound<'py, PyAny>> =
            path.into_iter().map(|q| pyo3::types::PyTuple::new(py, q).map(Bound::into_any)).collect::<PyResult<_>>()?;
        dict.set_item("path", PyList::new(py, corners)?)?;
        dict.set_item("samples", planned.samples)?;
        dict.set_item("checks", planned.checks)?;
        Ok(dict)
    }

    /// The joints' names, in the order the values are given.
    #[getter]
    fn joints(&self) -> Vec<String> {
        self.names.clone()
    }

    /// Each joint's least value (in or deg).
    #[getter]
    fn lower(&self) -> Vec<f64> {
        self.inner.space().lower.clone()
    }

    /// Each joint's greatest value (in or deg).
    #[getter]
    fn upper(&self) -> Vec<f64> {
        self.inner.space().upper.clone()
    }

    /// How far (in) one unit of each joint can move a point of the arm.
    #[getter]
    fn weights(&self) -> Vec<f64> {
        self.inner.space().weights.clone()
    }

    /// Where the joints stood when it was made.
    #[getter]
    fn start(&self) -> Vec<f64> {
        self.inner.start()
    }

    /// The margin kept (in).
    #[getter]
    fn margin(&self) -> f64 {
        self.inner.margin_in()
    }

    fn __repr__(&self) -> String {
        format!("FreeSpace(joints={:?}, margin={})", self.names, self.inner.margin_in())
    }
}
