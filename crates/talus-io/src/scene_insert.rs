//! The scene's keys for inserters (docs/scene.md, "Distributions" and `kind = "stream"`): a
//! size distribution (`diameter`), a shape or a weighted mixture of shapes (`shape`), a
//! stream's inlet. Each reads either a plain value or a table, with messages that say both.

use serde::de::{self, MapAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize};
use std::fmt;

/// `diameter = 0.005` or a distribution table.
#[derive(Clone, Debug, Serialize, PartialEq)]
#[serde(untagged)]
pub enum SizeSec {
    /// One diameter [m].
    Fixed(f64),
    /// A distribution.
    Dist(DistSec),
}

/// `{ uniform = [a, b] }`, `{ normal = { mean, std } }`, `{ lognormal = { median, sigma } }` or
/// `{ values = [...], weights = [...] }`; `basis = "number"` (default) or `"mass"`.
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DistSec {
    /// Uniform between two diameters.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub uniform: Option<[f64; 2]>,
    /// Normal, truncated at mean ± 3 std.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normal: Option<NormalSec>,
    /// Lognormal, truncated at ±3 sigma of ln d.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lognormal: Option<LogNormalSec>,
    /// Discrete diameters.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub values: Option<Vec<f64>>,
    /// Their weights.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub weights: Option<Vec<f64>>,
    /// Number or mass fractions.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub basis: Option<BasisSec>,
}

/// `normal = { mean, std }` [m].
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct NormalSec {
    /// Mean diameter.
    pub mean: f64,
    /// Standard deviation.
    pub std: f64,
}

/// `lognormal = { median, sigma }`: median diameter [m], standard deviation of ln d.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct LogNormalSec {
    /// Median diameter.
    pub median: f64,
    /// Standard deviation of ln d.
    pub sigma: f64,
}

/// `basis`: what the fractions of a distribution count.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum BasisSec {
    /// Particle number.
    Number,
    /// Mass.
    Mass,
}

/// `shape = "ball"` or `shape = { names = ["a", "b"], weights = [0.7, 0.3] }`.
#[derive(Clone, Debug, Serialize, PartialEq)]
#[serde(untagged)]
pub enum ShapeSel {
    /// One shape.
    Name(String),
    /// A mixture (number weights).
    Mix(MixSec),
}

/// A mixture of shapes.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MixSec {
    /// Shape names.
    pub names: Vec<String>,
    /// Their number weights (any positive scale).
    pub weights: Vec<f64>,
}

impl ShapeSel {
    /// The names and weights (one name: weight 1).
    pub fn entries(&self) -> Vec<(&str, f64)> {
        match self {
            ShapeSel::Name(n) => vec![(n.as_str(), 1.0)],
            ShapeSel::Mix(m) => m
                .names
                .iter()
                .enumerate()
                .map(|(k, n)| (n.as_str(), m.weights.get(k).copied().unwrap_or(f64::NAN)))
                .collect(),
        }
    }
}

/// A stream's `inlet`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum InletSec {
    /// A rectangle.
    Rectangle {
        /// Centre.
        center: [f64; 3],
        /// Direction particles enter in.
        normal: [f64; 3],
        /// Side lengths.
        size: [f64; 2],
        /// Direction of the first side (default: the x axis, or z when the normal is along x).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        along: Option<[f64; 3]>,
    },
    /// A disc.
    Disc {
        /// Centre.
        center: [f64; 3],
        /// Direction particles enter in.
        normal: [f64; 3],
        /// Radius.
        radius: f64,
    },
    /// A box filled at each insertion.
    Box {
        /// Lower corner.
        min: [f64; 3],
        /// Upper corner.
        max: [f64; 3],
    },
}

/// `scale = 1.2` or a distribution table of factors (the forms of [`SizeSec`]).
#[derive(Clone, Debug, Serialize, PartialEq)]
#[serde(transparent)]
pub struct ScaleSec(pub SizeSec);

/// Reads a [`SizeSec`]; the text says what its numbers are.
struct SizeVisitor(&'static str);

impl<'de> Visitor<'de> for SizeVisitor {
    type Value = SizeSec;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str(self.0)
    }
    fn visit_f64<E: de::Error>(self, v: f64) -> Result<SizeSec, E> {
        Ok(SizeSec::Fixed(v))
    }
    fn visit_i64<E: de::Error>(self, v: i64) -> Result<SizeSec, E> {
        Ok(SizeSec::Fixed(v as f64))
    }
    fn visit_u64<E: de::Error>(self, v: u64) -> Result<SizeSec, E> {
        Ok(SizeSec::Fixed(v as f64))
    }
    fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<SizeSec, A::Error> {
        DistSec::deserialize(de::value::MapAccessDeserializer::new(map)).map(SizeSec::Dist)
    }
}

impl<'de> Deserialize<'de> for SizeSec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(SizeVisitor(
            "a diameter in m, or a distribution such as { uniform = [0.004, 0.006] }",
        ))
    }
}

impl<'de> Deserialize<'de> for ScaleSec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(SizeVisitor(
            "a scale factor, or a distribution such as { uniform = [0.8, 1.25] }",
        ))
        .map(ScaleSec)
    }
}

struct ShapeVisitor;

impl<'de> Visitor<'de> for ShapeVisitor {
    type Value = ShapeSel;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a shape name, or a mixture such as { names = [\"a\", \"b\"], weights = [0.7, 0.3] }")
    }
    fn visit_str<E: de::Error>(self, v: &str) -> Result<ShapeSel, E> {
        Ok(ShapeSel::Name(v.to_string()))
    }
    fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<ShapeSel, A::Error> {
        MixSec::deserialize(de::value::MapAccessDeserializer::new(map)).map(ShapeSel::Mix)
    }
}

impl<'de> Deserialize<'de> for ShapeSel {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(ShapeVisitor)
    }
}
