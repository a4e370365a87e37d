//! Reading a trace for `aml.read_trace`: the numbers as raw little-endian arrays (which
//! `aml.trace` turns into numpy arrays without copying them element by element), the events
//! as lists of dicts.

use crate::errors::{aml_error, file_error};
use aml_sim::trace::{TraceError, TraceFile};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};
use std::path::PathBuf;

fn seconds(t_ns: u64) -> f64 {
    t_ns as f64 * 1e-9
}

fn f64_bytes<'a>(rows: impl Iterator<Item = &'a [f64]>) -> Vec<u8> {
    rows.flat_map(|row| row.iter().flat_map(|x| x.to_le_bytes())).collect()
}

fn ns_bytes(times: impl Iterator<Item = u64>) -> Vec<u8> {
    times.flat_map(u64::to_le_bytes).collect()
}

/// The contents of a trace file, for `aml.trace.Trace`.
#[pyfunction]
pub fn read_trace_data(py: Python<'_>, path: PathBuf) -> PyResult<Bound<'_, PyDict>> {
    let trace = match py.detach(|| TraceFile::open(&path)) {
        Ok(trace) => trace,
        Err(TraceError::Io { .. }) => {
            let err = std::fs::metadata(&path).err().unwrap_or_else(|| std::io::Error::other("unreadable"));
            return Err(file_error(&path, &err, "the trace"));
        }
        Err(err) => return Err(aml_error(py, "TraceError", err.to_string())),
    };
    let d = PyDict::new(py);
    d.set_item("metadata", &trace.metadata)?;
    let attachments = PyDict::new(py);
    for (name, bytes) in &trace.attachments {
        attachments.set_item(name, PyBytes::new(py, bytes))?;
    }
    d.set_item("attachments", attachments)?;
    d.set_item("cut_short", &trace.cut_short)?;
    d.set_item("counts", &trace.counts)?;
    d.set_item("joint_names", &trace.joint_names)?;
    d.set_item("joint_units", &trace.joint_units)?;
    d.set_item("sensor_names", &trace.sensor_names)?;
    d.set_item("sensor_units", Vec::<String>::new())?;
    d.set_item("end_ns", trace.end_ns)?;
    // A sample with the wrong number of values (a damaged file) would misalign the arrays.
    let joints: Vec<_> = trace
        .joints
        .iter()
        .filter(|s| s.position.len() == trace.joint_names.len() && s.velocity.len() == trace.joint_names.len())
        .collect();
    let sensors: Vec<_> = trace.sensors.iter().filter(|s| s.values.len() == trace.sensor_names.len()).collect();
    d.set_item("joints_t", PyBytes::new(py, &ns_bytes(joints.iter().map(|s| s.t_ns))))?;
    d.set_item("joints_position", PyBytes::new(py, &f64_bytes(joints.iter().map(|s| s.position.as_slice()))))?;
    d.set_item("joints_velocity", PyBytes::new(py, &f64_bytes(joints.iter().map(|s| s.velocity.as_slice()))))?;
    d.set_item("sensors_t", PyBytes::new(py, &ns_bytes(sensors.iter().map(|s| s.t_ns))))?;
    d.set_item("sensors_values", PyBytes::new(py, &f64_bytes(sensors.iter().map(|s| s.values.as_slice()))))?;
    let mut program = Vec::with_capacity(trace.program.len());
    for step in &trace.program {
        let r = PyDict::new(py);
        r.set_item("t", seconds(step.t_ns))?;
        r.set_item("event", &step.event)?;
        r.set_item("file", &step.file)?;
        r.set_item("line", step.line)?;
        r.set_item("column", step.column)?;
        r.set_item("text", &step.text)?;
        r.set_item("depth", step.depth)?;
        r.set_item("branch", step.branch)?;
        r.set_item("subr", &step.subr)?;
        if step.event == "error" {
            r.set_item("kind", &step.kind)?;
            r.set_item("message", &step.message)?;
            let stack = step
                .stack
                .iter()
                .map(|f| {
                    let frame = PyDict::new(py);
                    frame.set_item("subr", &f.subr)?;
                    frame.set_item("file", &f.file)?;
                    frame.set_item("line", f.line)?;
                    frame.set_item("column", f.column)?;
                    Ok(frame)
                })
                .collect::<PyResult<Vec<_>>>()?;
            r.set_item("stack", stack)?;
        }
        program.push(r);
    }
    d.set_item("program", program)?;
    let mut motion = Vec::with_capacity(trace.motions.len());
    for m in &trace.motions {
        let r = PyDict::new(py);
        r.set_item("t", seconds(m.t_ns))?;
        r.set_item("event", &m.event)?;
        r.set_item("move", m.number)?;
        r.set_item("joints", &m.joints)?;
        r.set_item("goals", &m.goals)?;
        r.set_item("reason", &m.reason)?;
        r.set_item("message", &m.message)?;
        r.set_item("duration", m.duration_s)?;
        motion.push(r);
    }
    d.set_item("motion", motion)?;
    let mut monitor = Vec::with_capacity(trace.trips.len());
    for trip in &trace.trips {
        let r = PyDict::new(py);
        r.set_item("t", seconds(trip.t_ns))?;
        r.set_item("move", trip.number)?;
        r.set_item("monitor", trip.monitor)?;
        r.set_item("sensor", &trip.sensor)?;
        r.set_item("value", trip.value)?;
        r.set_item("test", &trip.test)?;
        r.set_item("low", trip.low)?;
        r.set_item("high", trip.high)?;
        r.set_item("positions", &trip.positions)?;
        monitor.push(r);
    }
    d.set_item("monitor", monitor)?;
    let mut log = Vec::with_capacity(trace.log.len());
    for line in &trace.log {
        let r = PyDict::new(py);
        r.set_item("t", seconds(line.t_ns))?;
        r.set_item("level", line.level)?;
        r.set_item("message", &line.message)?;
        r.set_item("file", &line.file)?;
        r.set_item("line", line.line)?;
        log.push(r);
    }
    d.set_item("log", log)?;
    Ok(d)
}
