//! Classes of identical subsystems, keyed by a content hash of what makes a subsystem's
//! problem: its parameter values (full precision) and its number of in-neighbours.

use serde::{Deserialize, Serialize};
use smallgain_model::{fnv1a, Case};
use smallgain_network::{in_neighbours, NetworkError};
use std::collections::HashMap;

/// Subsystems that share one certificate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Class {
    /// Content hash (FNV-1a 64 of the canonical description), hex.
    pub key: String,
    /// The subsystem whose problem is solved for the class.
    pub representative: usize,
    /// All members, ascending.
    pub members: Vec<usize>,
}

/// Groups the network's subsystems into classes, in order of first appearance.
pub fn classes(case: &Case) -> Result<Vec<Class>, NetworkError> {
    let nbrs = in_neighbours(&case.network)?;
    let mut index: HashMap<String, usize> = HashMap::new();
    let mut out: Vec<Class> = Vec::new();
    for (i, nb) in nbrs.iter().enumerate() {
        let params = case.parameters_for(i);
        let mut canon = format!("in-degree={};", nb.len());
        for (k, v) in &params {
            canon.push_str(&format!("{k}={:016x};", v.to_bits()));
        }
        match index.get(&canon) {
            Some(&c) => out[c].members.push(i),
            None => {
                index.insert(canon.clone(), out.len());
                out.push(Class {
                    key: format!("{:016x}", fnv1a(canon.as_bytes())),
                    representative: i,
                    members: vec![i],
                });
            }
        }
    }
    Ok(out)
}
