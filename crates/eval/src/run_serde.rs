//! How a run's result is written to a shard file and read back
//! (`odocab scenario --shard`, `odocab merge`): every float exactly (serde_json's
//! float_roundtrip), NaN as `null` (a run shorter than the RPE's stretch has none),
//! estimator names back to the registry's.

use odocab_model::Pose2;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// A float that may be NaN: `null` for NaN.
pub mod nan_as_null {
    use super::*;

    /// Writes NaN as `null`.
    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        (!v.is_nan()).then_some(*v).serialize(s)
    }

    /// Reads `null` as NaN.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
    }
}

/// A pose as `[x, y, θ]`.
pub mod pose {
    use super::*;

    /// Writes `[x, y, θ]`.
    pub fn serialize<S: Serializer>(p: &Pose2, s: S) -> Result<S::Ok, S::Error> {
        [p.x, p.y, p.theta].serialize(s)
    }

    /// Reads `[x, y, θ]`.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Pose2, D::Error> {
        let [x, y, theta] = <[f64; 3]>::deserialize(d)?;
        Ok(Pose2::new(x, y, theta))
    }
}

/// `(estimator name, value)` pairs, the names read back as the registry's.
pub mod named {
    use super::*;
    use crate::registry::NAMES;

    /// Writes the pairs in their order.
    pub fn serialize<T: Serialize, S: Serializer>(
        pairs: &[(&'static str, T)],
        s: S,
    ) -> Result<S::Ok, S::Error> {
        pairs.serialize(s)
    }

    /// Reads the pairs; a name the registry does not know is an error.
    pub fn deserialize<'de, T: Deserialize<'de>, D: Deserializer<'de>>(
        d: D,
    ) -> Result<Vec<(&'static str, T)>, D::Error> {
        Vec::<(String, T)>::deserialize(d)?
            .into_iter()
            .map(|(name, v)| {
                NAMES
                    .iter()
                    .find(|n| **n == name)
                    .map(|n| (*n, v))
                    .ok_or_else(|| {
                        serde::de::Error::custom(format!(
                            "unknown estimator {name:?}; known: {}",
                            NAMES.join(", ")
                        ))
                    })
            })
            .collect()
    }
}
