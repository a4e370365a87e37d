//! The types of AL values as the checker sees them: scalars and vectors with their units'
//! dimension, rotations, frames, truth values and strings.

use std::fmt;

/// A dimension: the powers of length (inches), angle (degrees), force (ounces) and time
/// (seconds). AL's values are kept in these units; `*cm` and `*rad` convert into them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Dim(pub [i8; 4]);

impl Dim {
    /// A plain number.
    pub const NONE: Dim = Dim([0, 0, 0, 0]);
    /// Inches.
    pub const LENGTH: Dim = Dim([1, 0, 0, 0]);
    /// Degrees.
    pub const ANGLE: Dim = Dim([0, 1, 0, 0]);
    /// Ounces (force).
    pub const FORCE: Dim = Dim([0, 0, 1, 0]);
    /// Seconds.
    pub const TIME: Dim = Dim([0, 0, 0, 1]);
    /// Ounces times inches (torque).
    pub const TORQUE: Dim = Dim([1, 0, 1, 0]);

    /// The dimension of a product.
    pub fn times(self, other: Dim) -> Dim {
        Dim(std::array::from_fn(|i| self.0[i].saturating_add(other.0[i])))
    }

    /// The dimension of a quotient.
    pub fn over(self, other: Dim) -> Dim {
        Dim(std::array::from_fn(|i| self.0[i].saturating_sub(other.0[i])))
    }

    /// The dimension of a square root, when every power is even.
    pub fn sqrt(self) -> Option<Dim> {
        self.0.iter().all(|p| p % 2 == 0).then(|| Dim(self.0.map(|p| p / 2)))
    }
}

impl fmt::Display for Dim {
    /// `inches`, `ounces*inches`, `inches/seconds^2`, or `no unit`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        const NAMES: [&str; 4] = ["inches", "degrees", "ounces", "seconds"];
        let part = |positive: bool| -> Vec<String> {
            // Force before length, so a torque reads `ounces*inches` as AL writes it.
            [2, 0, 1, 3]
                .into_iter()
                .filter_map(|i| {
                    let p = if positive { self.0[i] } else { -self.0[i] };
                    match p {
                        p if p <= 0 => None,
                        1 => Some(NAMES[i].to_string()),
                        p => Some(format!("{}^{p}", NAMES[i])),
                    }
                })
                .collect()
        };
        let (above, below) = (part(true), part(false));
        match (above.is_empty(), below.is_empty()) {
            (true, true) => write!(f, "no unit"),
            (false, true) => write!(f, "{}", above.join("*")),
            (true, false) => write!(f, "1/{}", below.join("/")),
            (false, false) => write!(f, "{}/{}", above.join("*"), below.join("/")),
        }
    }
}

/// The type of an AL value.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ty {
    /// A number with a dimension.
    Scalar(Dim),
    /// A 3-vector whose components have a dimension (a displacement in inches, a direction
    /// with no unit).
    Vector(Dim),
    /// A rotation.
    Rot,
    /// A frame (AL's FRAME and TRANS alike).
    Frame,
    /// A truth value.
    Bool,
    /// A string.
    Str,
    /// Not known, after an error already reported: nothing more is said about it.
    Unknown,
}

impl Ty {
    /// Whether a value of type `self` may go where `want` is expected.
    pub fn fits(self, want: Ty) -> bool {
        self == want || self == Ty::Unknown || want == Ty::Unknown
    }

    /// Its scalar or vector dimension.
    pub fn dim(self) -> Option<Dim> {
        match self {
            Ty::Scalar(d) | Ty::Vector(d) => Some(d),
            _ => None,
        }
    }
}

impl fmt::Display for Ty {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Ty::Scalar(Dim::NONE) => write!(f, "a scalar with no unit"),
            Ty::Scalar(d) => write!(f, "a scalar in {d}"),
            Ty::Vector(Dim::NONE) => write!(f, "a vector with no unit"),
            Ty::Vector(d) => write!(f, "a vector in {d}"),
            Ty::Rot => write!(f, "a rotation"),
            Ty::Frame => write!(f, "a frame"),
            Ty::Bool => write!(f, "a truth value"),
            Ty::Str => write!(f, "a string"),
            Ty::Unknown => write!(f, "a value of unknown type"),
        }
    }
}

/// AL's units: the factor into the unit kept (inches, degrees, ounces, seconds) and the
/// dimension.
pub fn unit(name: &str) -> Option<(f64, Dim)> {
    Some(match name {
        "INCHES" | "INCH" => (1.0, Dim::LENGTH),
        "FEET" | "FOOT" => (12.0, Dim::LENGTH),
        "CM" => (1.0 / 2.54, Dim::LENGTH),
        "MM" => (1.0 / 25.4, Dim::LENGTH),
        "DEG" | "DEGREES" | "DEGREE" => (1.0, Dim::ANGLE),
        "RAD" | "RADIANS" | "RADIAN" => (180.0 / std::f64::consts::PI, Dim::ANGLE),
        "OUNCES" | "OUNCE" | "OZ" => (1.0, Dim::FORCE),
        "LBS" | "POUNDS" | "POUND" => (16.0, Dim::FORCE),
        "SECONDS" | "SECOND" | "SEC" | "SECS" => (1.0, Dim::TIME),
        "MSEC" => (0.001, Dim::TIME),
        _ => return None,
    })
}

/// The type a procedure's parameter declares: `SCALAR`, `VECTOR`, `ROT`, `FRAME`, `TRANS`,
/// `BOOLEAN`, `STRING`, a scalar or vector after a dimension word (`DISTANCE`, `ANGLE`,
/// `TIME`, `TORQUE`; `FORCE` is a keyword of AL and cannot be one), or a dimension word
/// alone for a scalar of it.
pub fn declared(words: &[&str]) -> Option<Ty> {
    let dim = |word: &str| match word {
        "DISTANCE" => Some(Dim::LENGTH),
        "ANGLE" => Some(Dim::ANGLE),
        "TIME" => Some(Dim::TIME),
        "TORQUE" => Some(Dim::TORQUE),
        _ => None,
    };
    match words {
        ["SCALAR"] => Some(Ty::Scalar(Dim::NONE)),
        ["VECTOR"] => Some(Ty::Vector(Dim::NONE)),
        ["ROT"] => Some(Ty::Rot),
        ["FRAME"] | ["TRANS"] => Some(Ty::Frame),
        ["BOOLEAN"] => Some(Ty::Bool),
        ["STRING"] => Some(Ty::Str),
        [d] => dim(d).map(Ty::Scalar),
        [d, "SCALAR"] => dim(d).map(Ty::Scalar),
        [d, "VECTOR"] => dim(d).map(Ty::Vector),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dimensions_read_as_al_writes_them() {
        assert_eq!(Dim::TORQUE.to_string(), "ounces*inches");
        assert_eq!(Dim::LENGTH.over(Dim::TIME).over(Dim::TIME).to_string(), "inches/seconds^2");
        assert_eq!(Dim::NONE.over(Dim::TIME).to_string(), "1/seconds");
        assert_eq!(Dim::NONE.to_string(), "no unit");
        assert_eq!(Dim::LENGTH.times(Dim::LENGTH).sqrt(), Some(Dim::LENGTH));
        assert_eq!(Dim::LENGTH.sqrt(), None);
    }

    #[test]
    fn declarations_name_types() {
        assert_eq!(declared(&["DISTANCE", "VECTOR"]), Some(Ty::Vector(Dim::LENGTH)));
        assert_eq!(declared(&["ANGLE"]), Some(Ty::Scalar(Dim::ANGLE)));
        assert_eq!(declared(&["FRAME"]), Some(Ty::Frame));
        assert_eq!(declared(&[]), None);
        assert_eq!(declared(&["SCALAR", "VECTOR"]), None);
    }
}
