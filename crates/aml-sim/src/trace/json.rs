//! The per-tick messages (`/joints`, `/sensors`, `/tf`) written as JSON by hand: their fixed
//! parts escaped once ([`Layout`]), numbers through zmij and itoa, `/tf` poses as fixed
//! decimals. serde would take several times as long, and at 1 kHz these are most of a
//! trace's bytes. Every other message is serialised with serde (`messages.rs`).

use super::Channel;
use super::state::{Keyframes, Names};

/// The fixed parts of the per-tick messages, JSON-escaped once.
pub(super) struct Layout {
    joints: usize,
    sensors: usize,
    dt_s: f64,
    joints_head: Vec<u8>,
    sensor_keys: Vec<Vec<u8>>,
    frame_heads: Vec<Vec<u8>>,
}

/// A name as a JSON string.
fn quoted(name: &str) -> String {
    serde_json::to_string(name).unwrap_or_else(|_| "\"?\"".to_string())
}

impl Layout {
    pub(super) fn new(names: &Names) -> Layout {
        let Names { joint_names, units, sensor_names, frames, dt_s } = names;
        let dt_s = *dt_s;
        let list = |items: &mut dyn Iterator<Item = String>| items.collect::<Vec<_>>().join(",");
        let joints_head = format!(
            "{{\"names\":[{}],\"units\":[{}],\"position\":[",
            list(&mut joint_names.iter().map(|n| quoted(n))),
            list(&mut units.iter().map(|u| quoted(u)))
        );
        let sensor_keys = sensor_names
            .iter()
            .enumerate()
            .map(|(i, n)| format!("{}{}:", if i == 0 { "" } else { "," }, quoted(n)).into_bytes())
            .collect();
        let frame_heads = frames
            .iter()
            .map(|f| {
                format!("}},\"parent_frame_id\":\"world\",\"child_frame_id\":{},\"translation\":{{\"x\":", quoted(f))
                    .into_bytes()
            })
            .collect();
        Layout {
            joints: joint_names.len(),
            sensors: sensor_names.len(),
            dt_s,
            joints_head: joints_head.into_bytes(),
            sensor_keys,
            frame_heads,
        }
    }
}

/// A number as JSON (a non-finite one, which no sensor should give, as null).
fn number(out: &mut Vec<u8>, value: f64, buffer: &mut zmij::Buffer) {
    if value.is_finite() {
        out.extend_from_slice(buffer.format_finite(value).as_bytes());
    } else {
        out.extend_from_slice(b"null");
    }
}

/// What comes before each of a pose's seven numbers in a `/tf` transform (the frame's head
/// ends with the translation's `"x":`), and the decimals it is written to: positions to
/// 0.1 µm and quaternions to 1e-9, which keeps their text (and the time to write it) half as
/// long; the joints and sensors are written exactly.
const POSE_KEYS: [(&[u8], u32); 7] = [
    (b"", 7),
    (b",\"y\":", 7),
    (b",\"z\":", 7),
    (b"},\"rotation\":{\"x\":", 9),
    (b",\"y\":", 9),
    (b",\"z\":", 9),
    (b",\"w\":", 9),
];

/// `value` rounded to `decimals` places (at most 15), written as a plain decimal with the
/// trailing zeros dropped: `k / 10^decimals` for the nearest integer `k`, which a reader
/// parses to the double nearest that quotient, the same one `k as f64 / 10^decimals` gives.
/// Digits of an integer take a fraction of the time of a shortest round-trip search.
fn fixed(out: &mut Vec<u8>, value: f64, decimals: u32, int: &mut itoa::Buffer, float: &mut zmij::Buffer) {
    let unit = 10u64.pow(decimals);
    let scaled = (value * unit as f64).round();
    // Beyond 2^53 (or not finite) the integer is not exact: the general way.
    if !scaled.is_finite() || scaled.abs() >= 9.0e15 {
        number(out, scaled / unit as f64, float);
        return;
    }
    let k = scaled as i64;
    if k < 0 {
        out.push(b'-');
    }
    let magnitude = k.unsigned_abs();
    out.extend_from_slice(int.format(magnitude / unit).as_bytes());
    out.push(b'.');
    let mut fraction = magnitude % unit;
    if fraction == 0 {
        out.push(b'0');
        return;
    }
    let mut digits = [b'0'; 16];
    for slot in digits[..decimals as usize].iter_mut().rev() {
        *slot = b'0' + (fraction % 10) as u8;
        fraction /= 10;
    }
    let last = digits[..decimals as usize].iter().rposition(|&d| d != b'0').unwrap_or(0);
    out.extend_from_slice(&digits[..=last]);
}

fn numbers(out: &mut Vec<u8>, values: impl Iterator<Item = f64>, buffer: &mut zmij::Buffer) {
    for (i, value) in values.enumerate() {
        if i > 0 {
            out.push(b',');
        }
        number(out, value, buffer);
    }
}

/// Formats states into their three messages, remembering what `/tf` last carried of each
/// frame and the joints of the state before (for velocities).
pub(super) struct StateJson {
    layout: Layout,
    json: Vec<u8>,
    previous: Vec<f64>,
    pub(super) keyframes: Keyframes,
    float: zmij::Buffer,
    int: itoa::Buffer,
}

impl StateJson {
    pub(super) fn new(layout: Layout, keyframes: Keyframes) -> StateJson {
        StateJson {
            layout,
            json: Vec::with_capacity(8192),
            previous: Vec::new(),
            keyframes,
            float: zmij::Buffer::new(),
            int: itoa::Buffer::new(),
        }
    }

    /// Formats one state, as [`StateFormat::format`](super::state::StateFormat::format).
    pub(super) fn format<E>(
        &mut self,
        ns: u64,
        fresh: bool,
        due: bool,
        state: &[f64],
        mut put: impl FnMut(Channel, &[u8]) -> Result<(), E>,
    ) -> Result<(), E> {
        let layout = &self.layout;
        let (json, float) = (&mut self.json, &mut self.float);
        let (positions, rest) = state.split_at(layout.joints.min(state.len()));
        let (readings, poses) = rest.split_at(layout.sensors.min(rest.len()));
        json.clear();
        json.extend_from_slice(&layout.joints_head);
        let start = json.len();
        numbers(json, positions.iter().copied(), float);
        let formatted = start..json.len();
        json.extend_from_slice(b"],\"velocity\":[");
        if fresh || self.previous.len() != positions.len() {
            numbers(json, positions.iter().map(|_| 0.0), float);
        } else {
            let velocity = positions.iter().zip(&self.previous).map(|(p, q)| (p - q) / layout.dt_s);
            numbers(json, velocity, float);
        }
        json.extend_from_slice(b"],\"commanded\":[");
        // The servo follows its command exactly: the same numbers again.
        json.extend_from_within(formatted);
        json.extend_from_slice(b"]}");
        put(Channel::Joints, json)?;
        self.previous.clear();
        self.previous.extend_from_slice(positions);

        json.clear();
        json.extend_from_slice(b"{\"values\":{");
        for (key, value) in layout.sensor_keys.iter().zip(readings) {
            json.extend_from_slice(key);
            number(json, *value, float);
        }
        json.extend_from_slice(b"}}");
        put(Channel::Sensors, json)?;
        if due { self.tf(ns, fresh, poses, put) } else { Ok(()) }
    }

    /// `/tf` of the frames due at `ns`, if any is.
    pub(super) fn tf<E>(
        &mut self,
        ns: u64,
        fresh: bool,
        poses: &[f64],
        mut put: impl FnMut(Channel, &[u8]) -> Result<(), E>,
    ) -> Result<(), E> {
        let layout = &self.layout;
        let (json, int, float) = (&mut self.json, &mut self.int, &mut self.float);
        json.clear();
        json.extend_from_slice(b"{\"transforms\":[");
        let (sec, nsec) = (ns / 1_000_000_000, ns % 1_000_000_000);
        let mut first = true;
        for (frame, (head, pose)) in layout.frame_heads.iter().zip(poses.chunks_exact(7)).enumerate() {
            if !self.keyframes.due(frame, ns, fresh, pose) {
                continue;
            }
            if !first {
                json.push(b',');
            }
            first = false;
            json.extend_from_slice(b"{\"timestamp\":{\"sec\":");
            json.extend_from_slice(int.format(sec).as_bytes());
            json.extend_from_slice(b",\"nsec\":");
            json.extend_from_slice(int.format(nsec).as_bytes());
            json.extend_from_slice(head);
            for ((key, decimals), value) in POSE_KEYS.iter().zip(pose) {
                json.extend_from_slice(key);
                fixed(json, *value, *decimals, int, float);
            }
            json.extend_from_slice(b"}}");
        }
        json.extend_from_slice(b"]}");
        // No frame moved: no message.
        if first { Ok(()) } else { put(Channel::Tf, json) }
    }
}

#[cfg(test)]
mod tests {
    use super::fixed;
    use proptest::prelude::*;

    fn text(value: f64, decimals: u32) -> String {
        let mut out = Vec::new();
        fixed(&mut out, value, decimals, &mut itoa::Buffer::new(), &mut zmij::Buffer::new());
        String::from_utf8_lossy(&out).into_owned()
    }

    #[test]
    fn fixed_decimals_as_written() {
        assert_eq!(text(0.508, 7), "0.508");
        assert_eq!(text(-0.41909994, 7), "-0.4190999");
        assert_eq!(text(1e-7, 7), "0.0000001");
        assert_eq!(text(2.0, 9), "2.0");
        assert_eq!(text(-1e-12, 9), "0.0");
        assert_eq!(text(0.731688869123, 9), "0.731688869");
        assert_eq!(text(1e300, 7), "1e+300");
    }

    proptest! {
        /// What a reader parses is the value rounded to the decimals, to the bit.
        #[test]
        fn fixed_parses_to_the_rounded_value(value in -1.0e4f64..1.0e4, decimals in prop::sample::select(vec![7u32, 9])) {
            let written = text(value, decimals);
            let unit = 10f64.powi(decimals as i32);
            prop_assert_eq!(written.parse::<f64>().ok(), Some((value * unit).round() / unit), "{} as {}", value, written);
            prop_assert!(serde_json::from_str::<f64>(&written).is_ok());
        }
    }
}
