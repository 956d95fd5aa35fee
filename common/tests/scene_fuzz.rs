//! The scene parser and validator under fuzzing: every shipped scene, mutated at
//! random (values replaced by others of every type and size, lines dropped or
//! doubled, keys misspelt, bytes inserted, the text cut short), is parsed and
//! validated. Nothing may panic, and every error must say where it is (a line
//! or a key). The suite runs 2 000 inputs; the opt-in tier
//! (`cargo test --release -- --ignored`) runs 100 000. A failing input is
//! written to the system temp folder for reproduction.

use std::path::{Path, PathBuf};

/// A small deterministic generator (64-bit LCG, Knuth's constants), so that a
/// failure names a seed that reproduces it.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        self.0 >> 33
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// Values of every kind a user might write where a number, a string, an array or
/// a table is expected.
const VALUES: &[&str] = &[
    "0",
    "-1",
    "1",
    "0.0",
    "-0.0",
    "1e-300",
    "1e300",
    "1e999",
    "nan",
    "inf",
    "-inf",
    "3",
    "18446744073709551615",
    "-9223372036854775808",
    "\"\"",
    "\"box\"",
    "\"sphere\"",
    "\"no_slip\"",
    "\"continuity\"",
    "\"x * t\"",
    "\"math::sin(\"",
    "true",
    "false",
    "[]",
    "[0.0]",
    "[0.0, 0.0]",
    "[1.0, 2.0, 3.0]",
    "[1.0, 2.0, 3.0, 4.0]",
    "[nan, 0.0, 0.0]",
    "[-1e300, 0.0, 1e300]",
    "[\"a\", \"b\", \"c\"]",
    "{}",
    "{ angle = \"t\" }",
    "{ translate = [\"t\", \"0\", \"0\"] }",
    "{ translate = [\"1/(t-0.1)\", \"0\", \"0\"] }",
    "1979-05-27",
    "'''x'''",
];

const KEYS: &[&str] = &[
    "spacing",
    "min",
    "max",
    "shape",
    "radius",
    "center",
    "size",
    "point",
    "normal",
    "velocity",
    "density",
    "mass",
    "motion",
    "slip",
    "duration",
    "fps",
    "dt",
    "cfl",
    "gamma",
    "kernel",
    "c0_factor",
    "formula",
    "image",
    "height",
    "path",
    "speed",
    "direction",
    "fluid",
    "boundary",
    "epsilon",
    "delta",
];

fn mutate(text: &str, rng: &mut Rng) -> String {
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let rounds = 1 + rng.below(4);
    for _ in 0..rounds {
        if lines.is_empty() {
            break;
        }
        let i = rng.below(lines.len());
        match rng.below(9) {
            // Replace a value.
            0..=2 => {
                if let Some(eq) = lines[i].find('=') {
                    let v = VALUES[rng.below(VALUES.len())];
                    lines[i] = format!("{}= {v}", &lines[i][..eq]);
                }
            }
            // Drop a line.
            3 => {
                lines.remove(i);
            }
            // Double a line (duplicate keys, duplicate tables).
            4 => {
                let l = lines[i].clone();
                lines.insert(i, l);
            }
            // Misspell or swap a key.
            5 => {
                if let Some(eq) = lines[i].find('=') {
                    let k = KEYS[rng.below(KEYS.len())];
                    let mut key = k.to_string();
                    if rng.below(2) == 0 && key.len() > 2 {
                        key.remove(rng.below(key.len()));
                    }
                    lines[i] = format!("{key} {}", &lines[i][eq..]);
                }
            }
            // A new line with any key and value.
            6 => {
                let k = KEYS[rng.below(KEYS.len())];
                let v = VALUES[rng.below(VALUES.len())];
                lines.insert(i, format!("{k} = {v}"));
            }
            // Bytes inserted.
            7 => {
                let junk = ["[", "]", "\"", "=", "[[", "\u{0}", "é", "#", "\\", "{"];
                let pos = rng.below(lines[i].len() + 1);
                if lines[i].is_char_boundary(pos) {
                    lines[i].insert_str(pos, junk[rng.below(junk.len())]);
                }
            }
            // The text cut short.
            _ => lines.truncate(i),
        }
    }
    lines.join("\n")
}

fn scenes() -> Vec<(PathBuf, String)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes");
    let mut out: Vec<(PathBuf, String)> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| {
            let p = e.ok()?.path();
            (p.extension()? == "toml").then(|| {
                let text = std::fs::read_to_string(&p).unwrap();
                (p, text)
            })
        })
        .collect();
    out.sort();
    assert!(out.len() >= 5, "the shipped scenes are the fuzzer's seeds");
    out
}

fn fuzz(cases: usize, seed: u64) {
    let seeds = scenes();
    let mut rng = Rng(seed);
    let (mut accepted, mut rejected) = (0, 0);
    for case in 0..cases {
        let (path, text) = &seeds[case % seeds.len()];
        let input = mutate(text, &mut rng);
        // The error boxed: only whether it says where matters here.
        let outcome = std::panic::catch_unwind(|| {
            wcsph_common::scene::parse_scene(&input, path, &[]).map_err(Box::new)
        });
        let keep = |why: &str| {
            let out = std::env::temp_dir().join(format!("wcsph-fuzz-{seed}-{case}.toml"));
            std::fs::write(&out, &input).unwrap();
            panic!(
                "input {case} (seed {seed}, from {}) {why}; it is in {}",
                path.display(),
                out.display()
            );
        };
        match outcome {
            Err(_) => keep("panicked"),
            Ok(Ok(_)) => accepted += 1,
            Ok(Err(e)) => {
                if e.line.is_none() && e.key.is_empty() {
                    keep(&format!(
                        "gave an error that says neither line nor key: {e}"
                    ));
                }
                if e.message.is_empty() {
                    keep("gave an empty message");
                }
                rejected += 1;
            }
        }
    }
    println!(
        "{cases} mutated scenes: {accepted} accepted, {rejected} rejected with a located error"
    );
    // The mutations must reach the validator, not only the TOML parser.
    assert!(
        accepted > 0 && rejected > cases / 4,
        "{accepted} accepted, {rejected} rejected"
    );
}

#[test]
fn mutated_scenes_never_panic_and_every_error_says_where() {
    fuzz(2_000, 1);
}

#[test]
#[ignore = "opt-in tier: cargo test --release -- --ignored"]
fn a_hundred_thousand_mutated_scenes_never_panic() {
    fuzz(100_000, 2);
}
