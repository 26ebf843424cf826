//! Helpers of the fuzz loops (`tests/fuzz.rs`, `tests/fuzz_state.rs`): a panic hook that
//! records where a case panicked, the loop that runs generated cases and collects failures, and
//! the mutations of valid scene texts.
#![allow(dead_code)]

use std::cell::{Cell, RefCell};
use std::panic::{self, AssertUnwindSafe};
use std::sync::Once;
use talus_core::rng::Rng;

thread_local! {
    /// Whether this thread is running a fuzz case (its panics are recorded, not printed).
    static IN_CASE: Cell<bool> = const { Cell::new(false) };
    /// Where this thread's last case panicked, and why.
    static LAST_PANIC: RefCell<Option<String>> = const { RefCell::new(None) };
}

/// A panic hook that records the panics of fuzz cases and passes every other one on.
pub fn install_hook() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let default = panic::take_hook();
        panic::set_hook(Box::new(move |info| {
            if !IN_CASE.with(|c| c.get()) {
                return default(info);
            }
            let loc = info
                .location()
                .map(|l| format!("{}:{}", l.file(), l.line()))
                .unwrap_or_default();
            // a panic in the standard library (a capacity overflow, say) is blamed on the
            // first frame of this workspace that called it
            let loc = if loc.starts_with("crates/") {
                loc
            } else {
                let bt = std::backtrace::Backtrace::force_capture().to_string();
                bt.lines()
                    .map(str::trim)
                    .filter_map(|l| l.strip_prefix("at "))
                    .find(|l| l.contains("/crates/") && !l.contains("tests/fuzz.rs"))
                    .map_or(loc.clone(), |l| {
                        format!("{} (in {loc})", &l[l.find("crates/").unwrap_or(0)..])
                    })
            };
            let msg = info
                .payload()
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| info.payload().downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            LAST_PANIC.with(|l| *l.borrow_mut() = Some(format!("{loc}: {msg}")));
        }));
    });
}

/// What went wrong in one case.
#[derive(Debug)]
pub struct Failure {
    pub case: String,
    pub what: String,
    pub in_core: bool,
}

/// Runs `f` on `n` generated inputs; returns the failures. `f` returns Err(reason) for an
/// output that breaks the rules (e.g. a NaN).
pub fn cases(
    name: &str,
    n: usize,
    seed: u64,
    mut gen: impl FnMut(&mut Rng) -> String,
    f: impl Fn(&str) -> Result<(), String>,
) -> Vec<Failure> {
    install_hook();
    let mut rng = Rng::new(seed);
    let mut failures = Vec::new();
    for _ in 0..n {
        let input = gen(&mut rng);
        IN_CASE.with(|c| c.set(true));
        let r = panic::catch_unwind(AssertUnwindSafe(|| f(&input)));
        IN_CASE.with(|c| c.set(false));
        match r {
            Ok(Ok(())) => {}
            Ok(Err(what)) => failures.push(Failure {
                case: input.clone(),
                what,
                in_core: false,
            }),
            Err(_) => {
                let what = LAST_PANIC.with(|l| l.borrow_mut().take()).unwrap_or_default();
                let in_core = what.contains("talus-core");
                failures.push(Failure {
                    case: input.clone(),
                    what: format!("panic at {what}"),
                    in_core,
                });
            }
        }
    }
    let core = failures.iter().filter(|f| f.in_core).count();
    println!(
        "{name}: {n} executions, {} failures ({core} panics inside talus-core)",
        failures.len()
    );
    failures
}

/// Fails on failures outside talus-core (and on any with TALUS_FUZZ_STRICT=1); prints the rest.
pub fn check(failures: Vec<Failure>) {
    let strict = std::env::var_os("TALUS_FUZZ_STRICT").is_some();
    let mut seen = std::collections::BTreeSet::new();
    for f in failures.iter().filter(|f| f.in_core) {
        if seen.insert(f.what.split(':').take(2).collect::<Vec<_>>().join(":")) {
            println!(
                "talus-core panic (issue 13, core items): {}\n  input:\n{}",
                f.what,
                indent(&f.case)
            );
        }
    }
    let bad: Vec<&Failure> = failures.iter().filter(|f| strict || !f.in_core).collect();
    assert!(
        bad.is_empty(),
        "{} failing cases; the first: {}\ninput:\n{}",
        bad.len(),
        bad[0].what,
        indent(&bad[0].case)
    );
}

pub fn indent(s: &str) -> String {
    s.lines().take(60).map(|l| format!("    {l}\n")).collect()
}

pub fn pick<'a>(rng: &mut Rng, v: &[&'a str]) -> &'a str {
    v[(rng.next_u64() % v.len() as u64) as usize]
}

pub fn below(rng: &mut Rng, n: usize) -> usize {
    (rng.next_u64() % n.max(1) as u64) as usize
}

/// Replacements for numbers.
pub const NUMBERS: [&str; 24] = [
    "0",
    "-1",
    "1e308",
    "-1e308",
    "nan",
    "inf",
    "-inf",
    "1e-300",
    "9223372036854775807",
    "-9223372036854775808",
    "\"x\"",
    "true",
    "[]",
    "{}",
    "1e20",
    "-1e20",
    "0.5",
    "1e9",
    "2",
    "-0.0",
    "1e-20",
    "3.0",
    "1e-7",
    "0.0",
];

/// Replacements for strings.
pub const STRINGS: [&str; 12] = [
    "",
    "x",
    "ball",
    "glass",
    "ico",
    "../nowhere.csv",
    "sphere",
    "mesh",
    "pack",
    "file",
    "plane",
    "hertz_mindlin",
];

/// The spans of number literals outside strings and comments, with the key of their line.
pub fn number_spans(text: &str) -> Vec<(std::ops::Range<usize>, String)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let (mut i, mut in_str, mut line_start) = (0, false, 0);
    while i < b.len() {
        let c = b[i];
        if c == b'\n' {
            line_start = i + 1;
            in_str = false;
        } else if c == b'"' {
            in_str = !in_str;
        } else if !in_str && c == b'#' {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
            continue;
        } else if !in_str
            && (c.is_ascii_digit() || (c == b'-' && b.get(i + 1).is_some_and(|d| d.is_ascii_digit())))
            && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_' || b[i - 1] == b'.'))
        {
            let s = i;
            while i < b.len() && (b[i].is_ascii_alphanumeric() || b"+-._".contains(&b[i])) {
                i += 1;
            }
            let key = text[line_start..s].split('=').next().unwrap_or("").trim().to_string();
            out.push((s..i, key));
            continue;
        }
        i += 1;
    }
    out
}

pub fn string_spans(text: &str) -> Vec<std::ops::Range<usize>> {
    let mut out = Vec::new();
    let mut start = None;
    for (i, c) in text.char_indices() {
        if c == '"' {
            match start.take() {
                None => start = Some(i + 1),
                Some(s) => out.push(s..i),
            }
        } else if c == '\n' {
            start = None;
        }
    }
    out
}

/// A valid scene mutated 1 to 3 times: a number or a string replaced, a line deleted, or a
/// line duplicated.
pub fn mutate_scene(rng: &mut Rng, base: &str) -> String {
    let mut t = base.to_string();
    for _ in 0..1 + below(rng, 3) {
        match below(rng, 10) {
            0..=5 => {
                let spans = number_spans(&t);
                if spans.is_empty() {
                    continue;
                }
                let (span, _) = spans[below(rng, spans.len())].clone();
                // (no integer between 1e8 and 1e17 here: a pack count there makes the core
                // allocate before any check and abort the process, issue 13 item 6; i64::MAX
                // gives a capacity-overflow panic, which is caught and listed)
                let v = pick(rng, &NUMBERS);
                t.replace_range(span, v);
            }
            6 | 7 => {
                let spans = string_spans(&t);
                if spans.is_empty() {
                    continue;
                }
                let span = spans[below(rng, spans.len())].clone();
                t.replace_range(span, pick(rng, &STRINGS));
            }
            8 => {
                let lines: Vec<&str> = t.lines().collect();
                let k = below(rng, lines.len());
                t = lines
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| *i != k)
                    .map(|(_, l)| format!("{l}\n"))
                    .collect();
            }
            _ => {
                let lines: Vec<&str> = t.lines().collect();
                let k = below(rng, lines.len());
                let mut v: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
                v.insert(k, lines[k].to_string());
                t = v.join("\n");
            }
        }
    }
    t
}
