//! Fuzz target: the command line's number lists (`src/cli/q_arg.rs`: `--q`, `--goal`
//! of `fk`, `jacobian` and `step`), compiled into this test from the binary's source.
//! Inputs are lists of items — numbers, nasty numbers (NaN, inf, 1e309, hex, unicode
//! digits, signs alone), empty items, stray commas and whitespace — and random text.
//! Accepted lists have one finite value per item; rejections name the flag and the
//! item (its 1-based index) or the count. See `fuzz_support`.

mod fuzz_support;

/// What `src/cli/q_arg.rs` needs from its parent module (`src/cli/mod.rs`).
#[derive(Debug)]
struct UsageError(pub String);

#[path = "../src/cli/q_arg.rs"]
mod q_arg;

use fuzz_support::{Outcome, Target, nasty_number, run};
use q_arg::{parse_exact, parse_list};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;

#[derive(Debug)]
struct Case {
    text: String,
    expected: usize,
}

fn generate(rng: &mut ChaCha8Rng) -> Case {
    let text = if rng.random_bool(0.1) {
        (0..rng.random_range(0..20))
            .map(|_| char::from_u32(rng.random_range(0..0x3000)).unwrap_or(','))
            .collect()
    } else {
        let n = rng.random_range(0..9);
        let items: Vec<String> = (0..n)
            .map(|_| {
                let item = if rng.random_bool(0.6) {
                    format!("{}", rng.random_range(-4.0..4.0))
                } else {
                    nasty_number(rng)
                };
                let pad = [" ", "", "\t", "  "];
                format!(
                    "{}{item}{}",
                    pad[rng.random_range(0..4)],
                    pad[rng.random_range(0..4)]
                )
            })
            .collect();
        items.join(",")
    };
    Case {
        text,
        expected: rng.random_range(0..9),
    }
}

fn check(case: &Case) -> Result<Outcome, String> {
    let items = if case.text.trim().is_empty() {
        0
    } else {
        case.text.split(',').count()
    };
    let list = match parse_list("--q", &case.text) {
        Ok(v) => {
            if v.len() != items || v.iter().any(|x| !x.is_finite()) {
                return Err(format!("accepted {v:?} from {items} items"));
            }
            Some(v)
        }
        Err(UsageError(message)) => {
            let names_item = (1..=items).any(|i| message.contains(&format!("item {i} ")));
            if !(message.starts_with("--q: ") && names_item) {
                return Err(format!("rejection does not name flag and item: {message}"));
            }
            None
        }
    };
    match parse_exact("--goal", &case.text, case.expected, "a pose") {
        Ok(v) if list.as_ref() == Some(&v) && v.len() == case.expected => Ok(Outcome::Accepted),
        Ok(v) => Err(format!(
            "parse_exact accepted {v:?}, expected {}",
            case.expected
        )),
        Err(UsageError(message)) => {
            if !message.starts_with("--goal: ") {
                return Err(format!("rejection does not name the flag: {message}"));
            }
            let counted = list.as_ref().is_some_and(|v| {
                message.contains(&format!(
                    "{} values given, a pose needs {}",
                    v.len(),
                    case.expected
                ))
            });
            if list.is_none() || counted {
                Ok(Outcome::Rejected)
            } else {
                Err(format!(
                    "count rejection does not say the counts: {message}"
                ))
            }
        }
    }
}

#[test]
fn fuzz_cli_number_lists() {
    run(&Target::new("cli_numbers"), generate, check);
}
