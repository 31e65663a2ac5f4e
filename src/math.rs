//! Small numeric helpers shared by the control law.
//!
//! Fractional powers are CORE-MATH's correctly rounded `pow` (`core-math`):
//! a correctly rounded result is one number on every platform and compiler,
//! so two runs of one world write the same bytes, and it costs 27 ns against
//! 69 ns for `libm`'s (fdlibm's) `pow`, the law's largest single cost
//! (docs/performance.md). The other functions go through `libm`.

pub use rapier2d_f64::math::Vector as Vec2;

/// `sig^a(x) = |x|^a · sgn(x)`, the paper's signed power (section 3.1).
pub fn sig(x: f64, a: f64) -> f64 {
    if x == 0.0 {
        0.0
    } else {
        core_math::pow(x.abs(), a).copysign(x)
    }
}

/// `sig^a` applied to each coordinate of a planar vector.
pub fn sig2(v: Vec2, a: f64) -> Vec2 {
    Vec2::new(sig(v.x, a), sig(v.y, a))
}

/// `|x|^a` for `x ≥ 0`, correctly rounded.
pub fn pow(x: f64, a: f64) -> f64 {
    core_math::pow(x, a)
}

/// The instruction set CORE-MATH's C sources were compiled for (`TARGET_CPU`,
/// set in `.cargo/config.toml`), when the build said.
#[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
const POW_TARGET_CPU: Option<&str> = option_env!("TARGET_CPU");

/// The x86-64-v3 features beyond the baseline, which code compiled for it may use.
#[cfg(target_arch = "x86_64")]
fn missing_v3_features() -> Vec<&'static str> {
    let mut missing = Vec::new();
    macro_rules! need {
        ($($f:tt),*) => {$(if !std::arch::is_x86_feature_detected!($f) { missing.push($f); })*};
    }
    need!("avx", "avx2", "bmi1", "bmi2", "fma", "f16c", "lzcnt", "movbe");
    missing
}

/// Whether this CPU has the instructions the law's powers were compiled for:
/// an error saying what is missing and how to build for this CPU otherwise.
/// The binary and the Python package check it before anything runs; a
/// program embedding the library should too, as without them the first
/// power stops the process with an illegal instruction.
pub fn check_cpu() -> Result<(), String> {
    #[cfg(target_arch = "x86_64")]
    if matches!(POW_TARGET_CPU, Some("x86-64-v3")) {
        let missing = missing_v3_features();
        if !missing.is_empty() {
            return Err(lacks_v3(&missing));
        }
    }
    Ok(())
}

/// What [`check_cpu`] says of a CPU lacking the `missing` x86-64-v3 features.
#[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
fn lacks_v3(missing: &[&str]) -> String {
    format!(
        "this build of nsbsim needs an x86-64-v3 CPU (this one lacks {}): the law's \
         correctly rounded powers were compiled for it. Build for this CPU with \
         `cargo clean -p core-math-sys && TARGET_CPU=x86-64 cargo build --release`: \
         its runs write the same bytes, and its powers take about 3 times as long",
        missing.join(", ")
    )
}

/// Below this many agents, per-agent work stays on the calling thread:
/// handing it to rayon costs more than it saves.
pub(crate) const PARALLEL_MIN: usize = 512;

/// Agents per rayon task at least (keeps the hand-offs few).
const PARALLEL_CHUNK: usize = 128;

/// `f(i, &mut a[i])` for every agent `i`, on rayon's threads when there are
/// many. Each call writes its own slot and reads only what no call writes, so
/// the result is the same whatever the thread count or the order of the calls.
pub(crate) fn each_agent<A: Send>(a: &mut [A], f: impl Fn(usize, &mut A) + Sync + Send) {
    use rayon::prelude::*;
    if a.len() < PARALLEL_MIN {
        a.iter_mut().enumerate().for_each(|(i, x)| f(i, x));
    } else {
        a.par_iter_mut()
            .with_min_len(PARALLEL_CHUNK)
            .enumerate()
            .for_each(|(i, x)| f(i, x));
    }
}

/// [`each_agent`] over two per-agent slices of the same length.
pub(crate) fn each_agent_pair<A: Send, B: Send>(
    a: &mut [A],
    b: &mut [B],
    f: impl Fn(usize, &mut A, &mut B) + Sync + Send,
) {
    use rayon::prelude::*;
    assert_eq!(a.len(), b.len(), "one slot per agent in each slice");
    if a.len() < PARALLEL_MIN {
        a.iter_mut()
            .zip(b.iter_mut())
            .enumerate()
            .for_each(|(i, (x, y))| f(i, x, y));
    } else {
        a.par_iter_mut()
            .zip(b.par_iter_mut())
            .with_min_len(PARALLEL_CHUNK)
            .enumerate()
            .for_each(|(i, (x, y))| f(i, x, y));
    }
}

/// Scales `v` down to length `limit` when it is longer; leaves it alone otherwise.
pub fn clamp_length(v: Vec2, limit: f64) -> Vec2 {
    let len = v.length();
    if len > limit {
        v * (limit / len)
    } else {
        v
    }
}

/// `‖v‖∞`, the norm the paper bounds the force in.
pub fn inf_norm(v: Vec2) -> f64 {
    v.x.abs().max(v.y.abs())
}

/// A number as a message shows it: plain when it reads well (`0.01`,
/// `1000`), in exponent form when plain would print a run of zeros
/// (`1e-300`, `1e155`) — the same value, never 300 digits.
pub(crate) fn show(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && a.is_finite() && !(1e-5..1e15).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// `value` with at least `decimals` decimals, and more where needed to show
/// that it is on the wrong side of `limit` (`below`: value < limit, else
/// value > limit): 0.49996 against 0.5 prints 0.49996, not 0.500.
pub(crate) fn show_past(value: f64, limit: f64, below: bool, decimals: usize) -> String {
    let past = |x: f64| if below { x < limit } else { x > limit };
    if !value.is_finite() || !limit.is_finite() || !past(value) {
        return format!("{value:.decimals$}");
    }
    (decimals..=17)
        .map(|d| format!("{value:.d$}"))
        .find(|s| s.parse::<f64>().is_ok_and(past))
        .unwrap_or_else(|| format!("{value}"))
}

/// The top 53 bits of a 64-bit random output as a float in `[0, 1)`, exactly
/// (every such float is a multiple of 2⁻⁵³).
pub(crate) fn unit_interval(bits: u64) -> f64 {
    (bits >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// The same 53 bits as a float in `(0, 1]` (so a logarithm of it is finite).
pub(crate) fn unit_interval_above_zero(bits: u64) -> f64 {
    unit_interval(bits) + 1.0 / (1u64 << 53) as f64
}

/// A standard normal deviate by Box-Muller from `u1 ∈ (0, 1]` and `u2 ∈ [0, 1)`,
/// through `libm` so that every machine draws the same bits.
pub(crate) fn box_muller(u1: f64, u2: f64) -> f64 {
    libm::sqrt(-2.0 * libm::log(u1)) * libm::cos(std::f64::consts::TAU * u2)
}

/// The mean of a set of planar vectors (zero for an empty set).
pub(crate) fn mean(values: &[Vec2]) -> Vec2 {
    if values.is_empty() {
        return Vec2::ZERO;
    }
    values.iter().copied().sum::<Vec2>() / values.len() as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_agent_writes_every_slot_with_its_own_index_on_any_thread_count() {
        for n in [3, PARALLEL_MIN, 5 * PARALLEL_MIN + 7] {
            for threads in [1, 2] {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap();
                let (mut a, mut b) = (vec![0usize; n], vec![0.0f64; n]);
                pool.install(|| {
                    each_agent_pair(&mut a, &mut b, |i, x, y| {
                        *x = i * i;
                        *y = sig(i as f64 - 100.0, 0.7);
                    })
                });
                let mut c = vec![0usize; n];
                pool.install(|| each_agent(&mut c, |i, x| *x = 3 * i + 1));
                for i in 0..n {
                    assert_eq!(a[i], i * i);
                    assert_eq!(b[i], sig(i as f64 - 100.0, 0.7));
                    assert_eq!(c[i], 3 * i + 1);
                }
            }
        }
    }

    #[test]
    fn the_machine_building_the_tests_runs_them() {
        // The tests run where they were built: this CPU has what the powers need.
        assert_eq!(check_cpu(), Ok(()));
        let message = lacks_v3(&["fma", "avx2"]);
        assert!(message.contains("lacks fma, avx2"), "{message}");
        assert!(
            message.contains("TARGET_CPU=x86-64 cargo build --release"),
            "{message}"
        );
    }

    #[test]
    fn numbers_show_without_runs_of_zeros() {
        assert_eq!(show(1e-300), "1e-300");
        assert_eq!(show(1e155), "1e155");
        assert_eq!(show(0.01), "0.01");
        assert_eq!(show(-2.5), "-2.5");
        assert_eq!(show(0.0), "0");
        assert_eq!(show(f64::INFINITY), "inf");
    }

    #[test]
    fn the_unit_intervals_reach_their_closed_end_and_stop_short_of_the_open_one() {
        // The extreme outputs: no bits set, every bit set.
        assert_eq!(unit_interval(0), 0.0);
        assert_eq!(unit_interval(u64::MAX), 1.0 - 2f64.powi(-53));
        assert_eq!(unit_interval_above_zero(0), 2f64.powi(-53));
        assert_eq!(unit_interval_above_zero(u64::MAX), 1.0);
        // The low 11 bits are dropped.
        assert_eq!(unit_interval(0x7ff), 0.0);
        assert_eq!(unit_interval(1 << 63), 0.5);
    }

    #[test]
    fn sig_is_odd_and_matches_power() {
        assert_eq!(sig(0.0, 0.6), 0.0);
        assert!((sig(8.0, 1.0 / 3.0) - 2.0).abs() < 1e-12);
        assert!((sig(-8.0, 1.0 / 3.0) + 2.0).abs() < 1e-12);
    }

    #[test]
    fn clamp_length_keeps_direction() {
        let v = clamp_length(Vec2::new(3.0, 4.0), 1.0);
        assert!((v.length() - 1.0).abs() < 1e-12);
        assert!((v.x / v.y - 0.75).abs() < 1e-12);
        assert_eq!(clamp_length(Vec2::new(0.3, 0.4), 1.0), Vec2::new(0.3, 0.4));
    }
}
