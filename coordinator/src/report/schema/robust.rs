//! The report's `robust` section: how robust classes were formed (`crate::robust`).

use serde::{Deserialize, Serialize};

/// How `run` groups subsystems into classes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ClassMode {
    /// Subsystems with identical parameters share a certificate.
    Exact,
    /// Subsystems whose parameters lie in one box share a certificate valid on the box
    /// (exact classes where that is not sound for the case).
    #[default]
    Robust,
}

/// The clustering's settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobustSettings {
    /// Stop when the boxes' total bound is within this factor of the estimated exact total.
    pub factor: f64,
    /// At most this many boxes.
    pub max_boxes: usize,
    /// Members per box solved exactly for the estimate.
    pub samples: usize,
}

impl Default for RobustSettings {
    fn default() -> Self {
        RobustSettings {
            factor: 2.0,
            max_boxes: 64,
            samples: 2,
        }
    }
}

/// The report's `robust` section: how the classes were formed. Not claims (the boxes are, in
/// `classes[].parameter_box`, and `verify` re-proves them); the estimate is an estimate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobustSummary {
    /// The classes used: `robust`, or `exact` when robust classes were asked for but are not
    /// sound for the case (`note` says why).
    pub mode: ClassMode,
    /// Why robust classes were not used, if they were not.
    pub note: Option<String>,
    /// The parameters the boxes range over.
    pub parameters: Vec<String>,
    /// The settings.
    pub settings: RobustSettings,
    /// Rounds of the k-d split.
    pub rounds: usize,
    /// Members solved exactly for the estimate.
    pub sampled: usize,
    /// `Σ n·b_box` over the boxes (before the union bound's cap at 1).
    pub box_total: f64,
    /// The estimated exact-classes total `Σ n·mean(sampled member bounds)`.
    pub estimated_exact_total: f64,
    /// Seconds spent solving the boxes (in this process).
    pub box_seconds: f64,
    /// Box certificates solved over all rounds (each a tube search over its box); absent in
    /// reports written before it was recorded.
    #[serde(default)]
    pub boxes_solved: usize,
}
