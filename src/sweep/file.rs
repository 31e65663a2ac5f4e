//! A sweep file, read and checked but not yet planned: its grid axes, random
//! keys and outputs, each value with where it is written.

use std::path::PathBuf;

use super::metric::{KeepLogs, Metric};

/// A random distribution of one dotted key.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Dist {
    Uniform(f64, f64),
    Normal(f64, f64),
    Choice(Vec<toml::Value>),
}

/// A place in the sweep file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub(crate) struct At {
    pub(crate) line: usize,
    pub(crate) column: usize,
}

#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Axis {
    pub(crate) key: String,
    /// Each value with where it is written.
    pub(crate) values: Vec<(toml::Value, At)>,
}

#[derive(Debug, Clone, PartialEq)]
pub(crate) struct RandomKey {
    pub(crate) key: String,
    pub(crate) dist: Dist,
    pub(crate) at: At,
}

#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Random {
    pub(crate) samples: usize,
    /// Where `samples` is written (or the `[random]` table, if it is not).
    pub(crate) samples_at: At,
    pub(crate) seed: u64,
    pub(crate) keys: Vec<RandomKey>,
}

/// A sweep file, read and checked (but not yet planned).
#[derive(Debug, Clone)]
pub struct SweepFile {
    /// As given on the command line (names it in messages).
    pub file: String,
    /// The sweep's `name`.
    pub name: String,
    /// The base world, relative to the sweep file's folder.
    pub base: PathBuf,
    pub(crate) grid: Vec<Axis>,
    pub(crate) random: Option<Random>,
    pub(crate) metrics: Vec<Metric>,
    pub(crate) keep_logs: KeepLogs,
}

impl SweepFile {
    /// Every swept key: grid keys, then random keys.
    pub fn keys(&self) -> Vec<String> {
        let mut keys: Vec<String> = self.grid.iter().map(|a| a.key.clone()).collect();
        if let Some(r) = &self.random {
            keys.extend(r.keys.iter().map(|k| k.key.clone()));
        }
        keys
    }

    /// The random keys only.
    pub(crate) fn random_keys(&self) -> Vec<String> {
        self.random
            .as_ref()
            .map(|r| r.keys.iter().map(|k| k.key.clone()).collect())
            .unwrap_or_default()
    }
}

/// A swept value as the table shows it: strings bare, numbers in Rust's
/// shortest round-trip form, in exponent form outside [1e-6, 1e21) as
/// JavaScript prints them (`1e300`, not 301 digits).
pub fn show_value(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        toml::Value::Float(f) if *f != 0.0 && !(1e-6..1e21).contains(&f.abs()) => format!("{f:e}"),
        toml::Value::Float(f) => format!("{f}"),
        toml::Value::Integer(i) => format!("{i}"),
        other => other.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_show_as_written() {
        let f = |x: f64| show_value(&toml::Value::Float(x));
        assert_eq!(f(17.4), "17.4");
        assert_eq!(f(0.1 + 0.2), "0.30000000000000004");
        assert_eq!(f(1e300), "1e300");
        assert_eq!(f(-2.5e-300), "-2.5e-300");
        assert_eq!(f(1e-6), "0.000001");
        assert_eq!(f(1e20), "100000000000000000000");
        assert_eq!(f(0.0), "0");
    }
}
