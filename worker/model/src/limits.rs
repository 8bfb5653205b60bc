//! Input limits: what a case may ask for before anything is allocated or solved, so that a
//! hostile or mistyped case is a located input error (exit 2) instead of exhausted memory,
//! an abort or hours of solving. `docs/case-format.md` ("Limits") lists every limit.
//!
//! Two limits depend on the machine and can be raised by the person running the tool (never by
//! the case file, which is the untrusted input): the estimated memory of the network
//! (`SMALLGAIN_MAX_MEMORY`) and the side of the largest Gram block of the SOS program
//! (`SMALLGAIN_MAX_GRAM`). The others are fixed constants.

/// Environment variable that overrides [`Limits::max_memory`] (bytes; suffixes `K`, `M`, `G`,
/// `T` are powers of 1024).
pub const MAX_MEMORY_VAR: &str = "SMALLGAIN_MAX_MEMORY";
/// Environment variable that overrides [`Limits::max_gram`].
pub const MAX_GRAM_VAR: &str = "SMALLGAIN_MAX_GRAM";
/// Default of [`Limits::max_memory`]: 4 GiB.
pub const DEFAULT_MAX_MEMORY: u64 = 4 << 30;
/// Default of [`Limits::max_gram`]: a 200 × 200 Gram block (20 100 unknowns in one PSD cone;
/// the examples' estimates are at most 35).
pub const DEFAULT_MAX_GRAM: u64 = 200;
/// Most boxes in one set (a state set, a region's `boxes`), and over all regions together
/// (the problem splits the state set by every region box, which is quadratic).
pub const MAX_BOXES: usize = 2_000;
/// The largest magnitude of a number of a case (bounds of sets, regions, intervals,
/// parameters, noise parameters, coupling weights, gains, margins, draws): `1e12`. Within it a
/// polynomial of degree up to 24 stays below `1e288` in f64 (no overflow in the interval
/// arithmetic of the verifier or in the simulation), and 16 significant digits still resolve
/// `1e-4` at the ends of the range; physical models in sensible units are far inside it.
/// A raw moment `E[sᵏ]` may be up to `MAX_MAGNITUDE^k` (that of a variable within the range,
/// capped at `1e300`).
pub const MAX_MAGNITUDE: f64 = 1e12;
/// The longest horizon of a safety task or a specification, in steps.
pub const MAX_HORIZON: u32 = 100_000;

/// The most steps of a specification's decomposition
/// (`smallgain_spec::decompose::Workload::steps`: the forward passes over `[0, M]` and the sum
/// sets of the horizons, which also bound Theorem 5.6's dynamic programme).
pub const MAX_SPEC_STEPS: u64 = 2_000_000_000;
/// The most bits of the decomposition's horizon sets (`(transitions + states) · M`: 125 MB).
pub const MAX_SPEC_BITS: u64 = 1_000_000_000;
/// The most reachability elements a specification may have (estimated: one per pair of
/// transitions, and one per run length through a self-loop state).
pub const MAX_SPEC_ELEMENTS: u64 = 1_000_000;

/// Estimated bytes per subsystem of a network (in-degrees, class assignment, report entries).
/// Measured: `run` on a ring of 10⁷ identical rooms peaks at 249 MB RSS (≈ 25 B per subsystem
/// with its 2 edges and the process itself); with [`BYTES_PER_EDGE`] the estimate of that ring
/// is 160 B per subsystem, ≈ 6× the measurement.
pub const BYTES_PER_SUBSYSTEM: u64 = 96;
/// Estimated bytes per edge of the network graph (a neighbour-list entry and a gain-graph edge
/// `(from, to, gain)`).
pub const BYTES_PER_EDGE: u64 = 32;

/// The limits that can be overridden from the environment.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Limits {
    /// The largest estimated memory of the network, in bytes.
    pub max_memory: u64,
    /// The largest side of a Gram block (the number of monomials in one SOS basis).
    pub max_gram: u64,
}

impl Default for Limits {
    fn default() -> Limits {
        Limits {
            max_memory: DEFAULT_MAX_MEMORY,
            max_gram: DEFAULT_MAX_GRAM,
        }
    }
}

/// An environment variable that does not hold a valid limit.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("environment variable {variable}: {message}")]
pub struct LimitsEnvError {
    /// The variable.
    pub variable: &'static str,
    /// What is wrong (the value is not echoed beyond a short prefix).
    pub message: String,
}

impl Limits {
    /// The defaults, overridden by [`MAX_MEMORY_VAR`] and [`MAX_GRAM_VAR`] where set.
    pub fn from_env() -> Result<Limits, LimitsEnvError> {
        let mut l = Limits::default();
        if let Some(v) = std::env::var_os(MAX_MEMORY_VAR) {
            l.max_memory = parse_size(&v.to_string_lossy()).ok_or_else(|| LimitsEnvError {
                variable: MAX_MEMORY_VAR,
                message: format!(
                    "`{}` is not a size; expected a positive number of bytes with an optional \
                     suffix K, M, G or T (e.g. 16G)",
                    short(&v.to_string_lossy())
                ),
            })?;
        }
        if let Some(v) = std::env::var_os(MAX_GRAM_VAR) {
            l.max_gram = match v.to_string_lossy().trim().parse::<u64>() {
                Ok(g) if g > 0 => g,
                _ => {
                    return Err(LimitsEnvError {
                        variable: MAX_GRAM_VAR,
                        message: format!(
                            "`{}` is not a positive integer (the largest Gram block side)",
                            short(&v.to_string_lossy())
                        ),
                    })
                }
            };
        }
        Ok(l)
    }
}

fn short(s: &str) -> String {
    let t: String = s.chars().take(16).filter(|c| !c.is_control()).collect();
    if s.chars().count() > 16 {
        format!("{t}…")
    } else {
        t
    }
}

/// `16G`, `512M`, `4096`: bytes (suffixes are powers of 1024).
pub fn parse_size(s: &str) -> Option<u64> {
    let s = s.trim();
    let (digits, shift) = match s.chars().last()?.to_ascii_uppercase() {
        'K' => (&s[..s.len() - 1], 10),
        'M' => (&s[..s.len() - 1], 20),
        'G' => (&s[..s.len() - 1], 30),
        'T' => (&s[..s.len() - 1], 40),
        _ => (s, 0),
    };
    let n: u64 = digits.trim().parse().ok()?;
    let v = n.checked_mul(1u64 << shift)?;
    (v > 0).then_some(v)
}

/// Estimated memory of a network of `subsystems` nodes and `edges` edges, in bytes
/// (saturating).
pub fn network_bytes(subsystems: u64, edges: u64) -> u64 {
    subsystems
        .saturating_mul(BYTES_PER_SUBSYSTEM)
        .saturating_add(edges.saturating_mul(BYTES_PER_EDGE))
}

/// A byte count for messages (`4.0 GiB`).
pub fn human_bytes(b: u64) -> String {
    const UNITS: [&str; 5] = ["B", "KiB", "MiB", "GiB", "TiB"];
    let mut v = b as f64;
    let mut u = 0;
    while v >= 1024.0 && u + 1 < UNITS.len() {
        v /= 1024.0;
        u += 1;
    }
    if u == 0 {
        format!("{b} B")
    } else {
        format!("{v:.1} {}", UNITS[u])
    }
}

/// `C(n, k)`, saturating at `u64::MAX`.
pub fn binomial(n: u64, k: u64) -> u64 {
    let k = k.min(n.saturating_sub(k));
    let mut r: u128 = 1;
    for i in 0..k {
        r = r * u128::from(n - i) / u128::from(i + 1);
        if r > u128::from(u64::MAX) {
            return u64::MAX;
        }
    }
    r as u64
}

/// The side of the Gram block of a polynomial of degree `degree` in `vars` variables: the
/// number of monomials of degree at most ⌈degree/2⌉, `C(vars + ⌈d/2⌉, vars)`.
pub fn gram_side(vars: u64, degree: u64) -> u64 {
    let half = degree.div_ceil(2);
    binomial(vars.saturating_add(half), vars)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_with_suffixes_and_reject_junk() {
        assert_eq!(parse_size("4096"), Some(4096));
        assert_eq!(parse_size("16G"), Some(16 << 30));
        assert_eq!(parse_size(" 2m "), Some(2 << 20));
        for bad in ["", "0", "G", "-1", "1.5G", "99999999999T", "x"] {
            assert_eq!(parse_size(bad), None, "{bad}");
        }
    }

    #[test]
    fn gram_sides_are_binomials() {
        // Degree-4 barrier in one state: 1, T, T² — a 3 × 3 block.
        assert_eq!(gram_side(1, 4), 3);
        // Degree 80 in 4 variables: C(44, 4).
        assert_eq!(gram_side(4, 80), 135_751);
        assert_eq!(gram_side(1000, 1000), u64::MAX);
        assert_eq!(binomial(5, 0), 1);
        assert_eq!(binomial(10, 3), 120);
    }

    #[test]
    fn memory_estimates_saturate_and_print() {
        assert_eq!(network_bytes(u64::MAX, 0), u64::MAX);
        assert_eq!(
            network_bytes(2, 1),
            2 * BYTES_PER_SUBSYSTEM + BYTES_PER_EDGE
        );
        assert_eq!(human_bytes(DEFAULT_MAX_MEMORY), "4.0 GiB");
        assert_eq!(human_bytes(10), "10 B");
    }
}
