//! Reading a sweep file with every problem located at its line and key.

use std::path::{Path, PathBuf};

use serde::de::IntoDeserializer;
use serde::Deserialize;
use toml::de::{DeTable, DeValue};
use toml::Spanned;

use super::file::{show_value, At, Axis, Dist, Random, RandomKey, SweepFile};
use super::metric::{KeepLogs, Metric, ALL_METRICS};
use super::plan::MAX_RUNS;
use crate::world::{check_dotted_key, WorldError, WorldErrors};

/// Whether two swept values set a key alike (`2` and `2.0` do).
fn same_value(a: &toml::Value, b: &toml::Value) -> bool {
    let number = |v: &toml::Value| match v {
        toml::Value::Integer(i) => Some(*i as f64),
        toml::Value::Float(f) => Some(*f),
        _ => None,
    };
    match (number(a), number(b)) {
        (Some(x), Some(y)) => x == y,
        _ => a == b,
    }
}

/// A number as written: `mantissa × 10^-scale` exactly, for a range's ends and
/// step (so its points are the decimals the user means).
#[derive(Debug, Clone, Copy)]
struct Decimal {
    mantissa: i128,
    scale: u32,
    integer: bool,
}

impl Decimal {
    /// The most decimal places kept (beyond, a range is computed in binary floats).
    const MAX_SCALE: u32 = 18;

    /// A TOML integer or float literal (`_` separators, exponents), if finite
    /// and within 10^±18 of precision.
    fn parse(text: &str, integer: bool) -> Option<Decimal> {
        let text = text.replace('_', "");
        let (number, exp) = match text.split_once(['e', 'E']) {
            Some((n, e)) => (n.to_string(), e.parse::<i32>().ok()?),
            None => (text.clone(), 0),
        };
        let (negative, digits) = match number.strip_prefix('-') {
            Some(d) => (true, d.to_string()),
            None => (false, number.trim_start_matches('+').to_string()),
        };
        let (whole, fraction) = digits.split_once('.').unwrap_or((&digits, ""));
        if whole.is_empty()
            || !(whole
                .chars()
                .chain(fraction.chars())
                .all(|c| c.is_ascii_digit()))
        {
            return None;
        }
        let mut mantissa: i128 = format!("{whole}{fraction}").parse().ok()?;
        let mut scale = fraction.len() as i32 - exp;
        while scale < 0 {
            mantissa = mantissa.checked_mul(10)?;
            scale += 1;
        }
        // Trailing zeros after the point say nothing about the value.
        while scale > 0 && mantissa % 10 == 0 {
            mantissa /= 10;
            scale -= 1;
        }
        let scale = u32::try_from(scale)
            .ok()
            .filter(|&s| s <= Self::MAX_SCALE)?;
        if mantissa.unsigned_abs() > 10u128.pow(30) {
            return None;
        }
        Some(Decimal {
            mantissa: if negative { -mantissa } else { mantissa },
            scale,
            integer,
        })
    }

    fn at_scale(self, scale: u32) -> i128 {
        self.mantissa * 10i128.pow(scale - self.scale)
    }

    /// from, from + step, … ≤ to, each the float nearest its decimal value
    /// (an integer division by a power of ten, correctly rounded): `Ok(None)`
    /// unless step > 0 and from ≤ to, `Err(count)` for more than [`MAX_RUNS`].
    fn points(from: Decimal, to: Decimal, step: Decimal) -> Result<Option<Vec<toml::Value>>, i128> {
        let scale = from.scale.max(to.scale).max(step.scale);
        let (a, b, s) = (
            from.at_scale(scale),
            to.at_scale(scale),
            step.at_scale(scale),
        );
        if s <= 0 || a > b {
            return Ok(None);
        }
        let n = (b - a) / s + 1;
        if n > MAX_RUNS as i128 {
            return Err(n);
        }
        let integer = from.integer && to.integer && step.integer;
        let unit = 10f64.powi(scale as i32);
        (0..n)
            .map(|k| {
                let m = a + k * s;
                if integer {
                    i64::try_from(m).ok().map(toml::Value::Integer)
                } else {
                    Some(toml::Value::Float(m as f64 / unit))
                }
            })
            .collect::<Option<Vec<_>>>()
            .map_or(Ok(None), |v| Ok(Some(v)))
    }
}

struct Reader<'a> {
    file: &'a str,
    text: &'a str,
    errors: Vec<WorldError>,
}

impl Reader<'_> {
    fn at(&self, offset: usize) -> At {
        let offset = offset.min(self.text.len());
        let mut o = offset;
        while o > 0 && !self.text.is_char_boundary(o) {
            o -= 1;
        }
        let before = &self.text[..o];
        At {
            line: before.matches('\n').count() + 1,
            column: before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1,
        }
    }

    fn error(&self, at: At, key: Option<&str>, message: String) -> WorldError {
        WorldError {
            file: self.file.to_string(),
            line: at.line,
            column: at.column,
            key: key.map(str::to_string),
            message,
        }
    }

    fn fail(&mut self, offset: usize, key: &str, message: String) {
        let e = self.error(self.at(offset), Some(key), message);
        self.errors.push(e);
    }

    /// Entries of a table in file order (the parsed map is sorted by key).
    fn entries<'t, 'i>(
        t: &'t DeTable<'i>,
    ) -> Vec<(
        &'t Spanned<std::borrow::Cow<'i, str>>,
        &'t Spanned<DeValue<'i>>,
    )> {
        let mut v: Vec<_> = t.iter().collect();
        v.sort_by_key(|(k, _)| k.span().start);
        v
    }

    fn unknown(&mut self, t: &DeTable<'_>, prefix: &str, allowed: &[&str]) {
        for (k, _) in Self::entries(t) {
            let name = k.get_ref().as_ref();
            if !allowed.contains(&name) {
                let key = if prefix.is_empty() {
                    name.to_string()
                } else {
                    format!("{prefix}.{name}")
                };
                let quoted: Vec<String> = allowed.iter().map(|a| format!("`{a}`")).collect();
                self.fail(
                    k.span().start,
                    &key,
                    format!("unknown key `{name}`, expected {}", quoted.join(", ")),
                );
            }
        }
    }

    fn number(&mut self, v: &Spanned<DeValue<'_>>, key: &str) -> Option<f64> {
        let x = match v.get_ref() {
            DeValue::Float(f) => f.as_str().replace('_', "").parse::<f64>().ok(),
            DeValue::Integer(i) => i.as_str().replace('_', "").parse::<f64>().ok(),
            _ => None,
        };
        match x {
            Some(x) if x.is_finite() => Some(x),
            _ => {
                self.fail(v.span().start, key, "expected a finite number".into());
                None
            }
        }
    }

    fn toml_value(&mut self, v: &Spanned<DeValue<'_>>, key: &str) -> Option<toml::Value> {
        match toml::Value::deserialize(v.clone().into_deserializer()) {
            Ok(x) => Some(x),
            Err(e) => {
                self.fail(v.span().start, key, e.message().to_string());
                None
            }
        }
    }

    fn dotted(&mut self, k: &Spanned<std::borrow::Cow<'_, str>>, section: &str) -> Option<String> {
        let key = k.get_ref().to_string();
        match check_dotted_key(&key) {
            Ok(()) => Some(key),
            Err(message) => {
                self.fail(k.span().start, &format!("{section}.\"{key}\""), message);
                None
            }
        }
    }

    fn grid(&mut self, v: &Spanned<DeValue<'_>>) -> Vec<Axis> {
        let Some(t) = v.get_ref().as_table() else {
            self.fail(
                v.span().start,
                "grid",
                "expected a [grid] table of `\"dotted.key\" = [values…]`".into(),
            );
            return Vec::new();
        };
        let mut axes = Vec::new();
        for (k, v) in Self::entries(t) {
            let Some(key) = self.dotted(k, "grid") else {
                continue;
            };
            if let Some(range) = v.get_ref().as_table() {
                if let Some(values) = self.range(range, v.span().start, &key) {
                    axes.push(Axis { key, values });
                }
                continue;
            }
            let Some(items) = v.get_ref().as_array() else {
                self.fail(
                    v.span().start,
                    &key,
                    format!("is a {}, expected an array of the values to sweep, e.g. `\"{key}\" = [1.0, 2.0]`, or `{{from = 1.0, to = 2.0, step = 0.5}}`", v.get_ref().type_str()),
                );
                continue;
            };
            if items.as_ref().is_empty() {
                self.fail(
                    v.span().start,
                    &key,
                    "is empty; expected at least one value".into(),
                );
                continue;
            }
            let mut values: Vec<(toml::Value, At)> = Vec::new();
            for item in items.iter() {
                let Some(x) = self.toml_value(item, &key) else {
                    continue;
                };
                // Two equal values would plan two runs of one world.
                if let Some((_, first)) = values.iter().find(|(y, _)| same_value(y, &x)) {
                    let message = format!(
                        "= {} is listed twice (first at {}:{}); list each value once",
                        show_value(&x),
                        first.line,
                        first.column
                    );
                    self.fail(item.span().start, &key, message);
                    continue;
                }
                values.push((x, self.at(item.span().start)));
            }
            axes.push(Axis { key, values });
        }
        axes
    }

    /// `{from = A, to = B, step = S}`: A, A + S, … up to B. Each point is
    /// computed in decimal, at the precision the three are written with
    /// (`from = 17.0, step = 0.2` gives 17.4, never 17.400000000000002), and
    /// is an integer when all three are. Every point is located at the table.
    fn range(
        &mut self,
        t: &DeTable<'_>,
        offset: usize,
        key: &str,
    ) -> Option<Vec<(toml::Value, At)>> {
        const EXPECTED: &str =
            "expected `{from = A, to = B, step = S}` with finite numbers, S > 0 and A ≤ B";
        let before = self.errors.len();
        self.unknown(t, key, &["from", "to", "step"]);
        let mut parts = Vec::new();
        for name in ["from", "to", "step"] {
            match t.iter().find(|(k, _)| k.get_ref().as_ref() == name) {
                Some((_, v)) => parts.push(self.decimal(v, key)),
                None => {
                    self.fail(offset, key, format!("`{name}` is missing; {EXPECTED}"));
                    parts.push(None);
                }
            }
        }
        let [Some(from), Some(to), Some(step)] = [parts[0], parts[1], parts[2]] else {
            return None;
        };
        if self.errors.len() > before {
            return None;
        }
        let at = self.at(offset);
        match Decimal::points(from, to, step) {
            Ok(Some(points)) => Some(points.into_iter().map(|v| (v, at)).collect()),
            Ok(None) => {
                self.fail(offset, key, EXPECTED.into());
                None
            }
            Err(n) => {
                self.fail(
                    offset,
                    key,
                    format!("has {n} points, more than the {MAX_RUNS} runs a sweep may plan"),
                );
                None
            }
        }
    }

    fn decimal(&mut self, v: &Spanned<DeValue<'_>>, key: &str) -> Option<Decimal> {
        let parsed = match v.get_ref() {
            DeValue::Integer(i) => Decimal::parse(i.as_str(), true),
            DeValue::Float(f) => Decimal::parse(f.as_str(), false),
            _ => None,
        };
        if parsed.is_none() {
            self.fail(
                v.span().start,
                key,
                "expected a finite number (a range's `from`, `to` and `step`)".into(),
            );
        }
        parsed
    }

    fn random(&mut self, v: &Spanned<DeValue<'_>>) -> Option<Random> {
        let Some(t) = v.get_ref().as_table() else {
            self.fail(v.span().start, "random", "expected a [random] table".into());
            return None;
        };
        let mut samples = None;
        let mut samples_at = self.at(v.span().start);
        let mut seed = 0u64;
        let mut keys = Vec::new();
        for (k, v) in Self::entries(t) {
            match k.get_ref().as_ref() {
                "samples" => match v
                    .get_ref()
                    .as_integer()
                    .and_then(|i| i.as_str().parse::<usize>().ok())
                {
                    Some(n) if (1..=MAX_RUNS).contains(&n) => {
                        samples = Some(n);
                        samples_at = self.at(v.span().start);
                    }
                    _ => self.fail(
                        v.span().start,
                        "random.samples",
                        format!("expected a whole number of samples from 1 to {MAX_RUNS}"),
                    ),
                },
                "seed" => match v
                    .get_ref()
                    .as_integer()
                    .and_then(|i| i.as_str().parse::<u64>().ok())
                {
                    Some(s) => seed = s,
                    None => self.fail(
                        v.span().start,
                        "random.seed",
                        "expected a whole number ≥ 0".into(),
                    ),
                },
                _ => {
                    let Some(key) = self.dotted(k, "random") else {
                        continue;
                    };
                    if let Some(dist) = self.dist(v, &key) {
                        keys.push(RandomKey {
                            key,
                            dist,
                            at: self.at(v.span().start),
                        });
                    }
                }
            }
        }
        match samples {
            Some(samples) => Some(Random {
                samples,
                samples_at,
                seed,
                keys,
            }),
            None => {
                self.fail(
                    v.span().start,
                    "random.samples",
                    "is missing; expected `samples = N`, the number of random samples".into(),
                );
                None
            }
        }
    }

    fn dist(&mut self, v: &Spanned<DeValue<'_>>, key: &str) -> Option<Dist> {
        const EXPECTED: &str =
            "expected `{uniform = [lo, hi]}`, `{normal = [mean, sd]}` or `{choice = [a, b, …]}`";
        let entries: Vec<_> = v
            .get_ref()
            .as_table()
            .map(Self::entries)
            .unwrap_or_default();
        let [(kind, args)] = entries.as_slice() else {
            self.fail(v.span().start, key, EXPECTED.into());
            return None;
        };
        let kind_name = kind.get_ref().as_ref();
        let Some(items) = args.get_ref().as_array() else {
            self.fail(args.span().start, key, EXPECTED.into());
            return None;
        };
        let items = items.as_ref();
        match kind_name {
            "uniform" | "normal" => {
                if items.len() != 2 {
                    self.fail(
                        args.span().start,
                        key,
                        format!("`{kind_name}` takes two numbers; {EXPECTED}"),
                    );
                    return None;
                }
                let a = self.number(&items[0], key)?;
                let b = self.number(&items[1], key)?;
                if kind_name == "uniform" {
                    if a > b {
                        self.fail(
                            args.span().start,
                            key,
                            format!("`uniform = [{a}, {b}]`: expected lo ≤ hi"),
                        );
                        return None;
                    }
                    Some(Dist::Uniform(a, b))
                } else {
                    if b < 0.0 {
                        self.fail(
                            args.span().start,
                            key,
                            format!("`normal = [{a}, {b}]`: expected sd ≥ 0"),
                        );
                        return None;
                    }
                    Some(Dist::Normal(a, b))
                }
            }
            "choice" => {
                if items.is_empty() {
                    self.fail(
                        args.span().start,
                        key,
                        "`choice` is empty; expected at least one value".into(),
                    );
                    return None;
                }
                let values: Option<Vec<_>> =
                    items.iter().map(|i| self.toml_value(i, key)).collect();
                values.map(Dist::Choice)
            }
            other => {
                self.fail(
                    kind.span().start,
                    key,
                    format!("unknown distribution `{other}`; {EXPECTED}"),
                );
                None
            }
        }
    }

    fn outputs(&mut self, v: &Spanned<DeValue<'_>>) -> (Vec<Metric>, KeepLogs) {
        let mut metrics = ALL_METRICS.to_vec();
        let mut keep = KeepLogs::Failed;
        let Some(t) = v.get_ref().as_table() else {
            self.fail(
                v.span().start,
                "outputs",
                "expected an [outputs] table".into(),
            );
            return (metrics, keep);
        };
        self.unknown(t, "outputs", &["metrics", "keep_logs"]);
        for (k, v) in Self::entries(t) {
            match k.get_ref().as_ref() {
                "metrics" => {
                    let names: Vec<&str> = ALL_METRICS.iter().map(|m| m.name()).collect();
                    let expected = names
                        .iter()
                        .map(|n| format!("`{n}`"))
                        .collect::<Vec<_>>()
                        .join(", ");
                    let Some(items) = v.get_ref().as_array() else {
                        self.fail(
                            v.span().start,
                            "outputs.metrics",
                            format!("expected an array of {expected}"),
                        );
                        continue;
                    };
                    let mut chosen = Vec::new();
                    for item in items.iter() {
                        match item.get_ref().as_str().and_then(Metric::parse) {
                            Some(m) if !chosen.contains(&m) => chosen.push(m),
                            Some(m) => self.fail(
                                item.span().start,
                                "outputs.metrics",
                                format!("`{}` is listed twice", m.name()),
                            ),
                            None => self.fail(
                                item.span().start,
                                "outputs.metrics",
                                format!("unknown figure of merit; expected one of {expected}"),
                            ),
                        }
                    }
                    // wall time, when asked for, is always the last column.
                    chosen.sort_by_key(|m| *m == Metric::WallTime);
                    metrics = chosen;
                }
                "keep_logs" => match v.get_ref().as_str() {
                    Some("all") => keep = KeepLogs::All,
                    Some("failed") => keep = KeepLogs::Failed,
                    Some("none") => keep = KeepLogs::None,
                    _ => self.fail(
                        v.span().start,
                        "outputs.keep_logs",
                        "expected \"all\", \"failed\" or \"none\"".into(),
                    ),
                },
                _ => {}
            }
        }
        (metrics, keep)
    }
}

impl SweepFile {
    /// Reads a sweep file; every problem is one located error.
    pub fn load(path: &Path) -> Result<SweepFile, WorldErrors> {
        let file = path.display().to_string();
        let text = crate::world::read_world_text(path).map_err(|e| {
            WorldErrors(vec![WorldError {
                file: file.clone(),
                line: 0,
                column: 0,
                key: None,
                message: format!("cannot read the sweep file: {e}"),
            }])
        })?;
        let folder = path.parent().unwrap_or(Path::new(""));
        SweepFile::parse(&text, &file, folder)
    }

    /// Parses sweep-file text; `base` is taken relative to `folder`.
    pub fn parse(text: &str, file: &str, folder: &Path) -> Result<SweepFile, WorldErrors> {
        let mut r = Reader {
            file,
            text,
            errors: Vec::new(),
        };
        let doc = match DeTable::parse(text) {
            Ok(doc) => doc,
            Err(e) => {
                let at = r.at(e.span().map_or(0, |s| s.start));
                return Err(WorldErrors(vec![r.error(
                    at,
                    None,
                    format!("invalid TOML: {}", e.message().trim()),
                )]));
            }
        };
        let t = doc.get_ref();
        r.unknown(
            t,
            "",
            &["name", "description", "base", "grid", "random", "outputs"],
        );
        let get = |key: &str| {
            t.iter()
                .find(|(k, _)| k.get_ref().as_ref() == key)
                .map(|(_, v)| v)
        };
        let name = match get("name").map(|v| (v, v.get_ref().as_str())) {
            Some((_, Some(n)))
                if !n.is_empty() && !n.contains(['/', '\\']) && !n.contains(char::is_control) =>
            {
                n.to_string()
            }
            Some((v, _)) => {
                // A control character (a newline…) would reach the batch script's shell.
                r.fail(
                    v.span().start,
                    "name",
                    "expected a non-empty string without slashes or control characters (newlines, tabs…)".into(),
                );
                String::new()
            }
            None => {
                r.fail(
                    0,
                    "name",
                    "is missing; expected `name = \"…\"`, the sweep's name".into(),
                );
                String::new()
            }
        };
        let base = match get("base").map(|v| (v, v.get_ref().as_str())) {
            Some((_, Some(b))) => folder.join(b),
            Some((v, None)) => {
                r.fail(
                    v.span().start,
                    "base",
                    "expected a string: the world file, relative to the sweep file".into(),
                );
                PathBuf::new()
            }
            None => {
                r.fail(0, "base", "is missing; expected `base = \"../worlds/….toml\"`, relative to the sweep file".into());
                PathBuf::new()
            }
        };
        let grid = get("grid").map(|v| r.grid(v)).unwrap_or_default();
        let random = get("random").and_then(|v| r.random(v));
        let (metrics, keep_logs) = match get("outputs") {
            Some(v) => r.outputs(v),
            None => (ALL_METRICS.to_vec(), KeepLogs::Failed),
        };
        if let Some(random) = &random {
            for k in &random.keys {
                if grid.iter().any(|a| a.key == k.key) {
                    let e = r.error(
                        k.at,
                        Some(&k.key),
                        "is both in [grid] and in [random]; sweep each key in one of them".into(),
                    );
                    r.errors.push(e);
                }
            }
        }
        if grid.is_empty()
            && random.as_ref().is_none_or(|r| r.keys.is_empty())
            && r.errors.is_empty()
        {
            r.fail(0, "grid", "nothing to sweep: expected a [grid] or a [random] table with at least one dotted world key".into());
        }
        if !r.errors.is_empty() {
            let mut errors = r.errors;
            errors.sort_by_key(|e| (e.line, e.column));
            return Err(WorldErrors(errors));
        }
        Ok(SweepFile {
            file: file.to_string(),
            name,
            base,
            grid,
            random,
            metrics,
            keep_logs,
        })
    }
}
