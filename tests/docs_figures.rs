//! The documentation's experiment figures are what the main command prints and draws:
//! the README's first command (`experiment --out out/experiment --json
//! out/experiment.json`, seed 1) is run as the README writes it, and
//!
//! * the README's table (the block `experiment`) equals its output line for line — the
//!   wall-time line with its two machine-dependent numbers (seconds, threads) as `…`;
//! * the following and jog tables of `docs/experiments.md` equal those sections of it;
//! * every figure it writes equals the file of that name in `docs/figures`, byte for
//!   byte (PNG and SVG).
//!
//! `scripts/figures.sh experiment` regenerates all of them; a failure says so.

use std::path::{Path, PathBuf};
use std::process::Command;

/// The README's main command, as a user types it.
const MAIN_COMMAND: &str =
    "cargo run --release -- experiment --out out/experiment --json out/experiment.json";
/// The README's test command.
const TEST_COMMAND: &str = "scripts/test-all.sh";
const REGENERATE: &str = "run scripts/figures.sh experiment";

fn repo(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(path)
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The lines of the generated block `name` of a Markdown file, without its code fence.
fn block(file: &str, name: &str) -> Vec<String> {
    let text = read(&repo(file));
    let begin = format!("<!-- figures.sh: {name} -->");
    let start = text
        .lines()
        .position(|l| l.trim() == begin)
        .unwrap_or_else(|| panic!("{file}: no '{begin}' line"));
    let lines: Vec<String> = text
        .lines()
        .skip(start + 1)
        .take_while(|l| l.trim() != "<!-- /figures.sh -->")
        .map(str::to_owned)
        .collect();
    assert!(
        lines.first().is_some_and(|l| l == "```text") && lines.last().is_some_and(|l| l == "```"),
        "{file}: block '{name}' is not one ```text fence: {lines:#?}"
    );
    lines[1..lines.len() - 1].to_vec()
}

/// `1360 trials in 41.3 s wall time (seed 1, 2 threads)` with both numbers as `…`.
fn elide_wall_time(line: &str) -> String {
    let Some((count, rest)) = line.split_once(" trials in ") else {
        return line.to_owned();
    };
    let Some((_, rest)) = rest.split_once(" s wall time (seed ") else {
        return line.to_owned();
    };
    let Some((seed, rest)) = rest.split_once(", ") else {
        return line.to_owned();
    };
    if rest.strip_suffix(" threads)").is_none() {
        return line.to_owned();
    }
    format!("{count} trials in … s wall time (seed {seed}, … threads)")
}

/// The section of the output that starts with a line whose first word is `word`, up to
/// the next blank line or the wall-time line.
fn section(output: &[String], word: &str) -> Vec<String> {
    output
        .iter()
        .skip_while(|l| l.split_whitespace().next() != Some(word))
        .take_while(|l| !l.trim().is_empty() && !l.contains(" trials in "))
        .cloned()
        .collect()
}

fn assert_lines(what: &str, documented: &[String], printed: &[String]) {
    let first_difference = documented
        .iter()
        .zip(printed)
        .position(|(d, p)| d != p)
        .or_else(|| {
            (documented.len() != printed.len()).then(|| documented.len().min(printed.len()))
        });
    if let Some(i) = first_difference {
        panic!(
            "{what} differs from the main command's output at line {} ({REGENERATE}):\n\
             documented: {:?}\nprinted:    {:?}\n\nprinted in full:\n{}",
            i + 1,
            documented.get(i),
            printed.get(i),
            printed.join("\n")
        );
    }
}

#[test]
fn the_docs_show_what_the_main_command_prints_and_draws() {
    let readme = read(&repo("README.md"));
    for command in [MAIN_COMMAND, TEST_COMMAND] {
        assert!(
            readme.lines().any(|l| l.trim() == command),
            "README.md no longer gives the command '{command}' on a line of its own"
        );
    }
    let work = tempfile::tempdir().unwrap();
    let args: Vec<&str> = MAIN_COMMAND
        .split_whitespace()
        .skip_while(|a| *a != "--")
        .skip(1)
        .collect();
    let out = Command::new(env!("CARGO_BIN_EXE_whole_body_servo"))
        .args(&args)
        .current_dir(work.path())
        .output()
        .expect("run whole_body_servo experiment");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "experiment failed ({}):\n{stdout}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    let printed: Vec<String> = stdout.lines().map(elide_wall_time).collect();
    assert!(
        printed
            .iter()
            .any(|l| l.contains(" trials in … s wall time (seed 1, … threads)")),
        "no wall-time line:\n{stdout}"
    );

    assert_lines(
        "README.md's experiment table",
        &block("README.md", "experiment"),
        &printed,
    );
    for (name, word) in [
        ("experiment-following", "following"),
        ("experiment-jog", "jog"),
    ] {
        let printed_section = section(&printed, word);
        assert!(printed_section.len() > 1, "no '{word}' table:\n{stdout}");
        assert_lines(
            &format!("docs/experiments.md's block {name}"),
            &block("docs/experiments.md", name),
            &printed_section,
        );
    }

    let drawn = work.path().join("out/experiment");
    let mut figures: Vec<PathBuf> = std::fs::read_dir(&drawn)
        .unwrap_or_else(|e| panic!("{}: {e}", drawn.display()))
        .map(|entry| entry.unwrap().path())
        .collect();
    figures.sort();
    assert!(figures.len() >= 12, "figures drawn: {figures:?}");
    for figure in figures {
        let name = figure.file_name().unwrap().to_string_lossy().into_owned();
        let documented = repo("docs/figures").join(&name);
        let same = std::fs::read(&documented).is_ok_and(|d| d == std::fs::read(&figure).unwrap());
        assert!(
            same,
            "docs/figures/{name} is not the figure the main command draws ({REGENERATE})"
        );
    }
}

#[test]
fn the_wall_time_line_is_elided_and_other_lines_are_kept() {
    assert_eq!(
        elide_wall_time("1360 trials in 41.3 s wall time (seed 1, 2 threads)"),
        "1360 trials in … s wall time (seed 1, … threads)"
    );
    for kept in [
        "arm-random                      100       100   100 %",
        "80 trials in a hurry",
        "",
    ] {
        assert_eq!(elide_wall_time(kept), kept);
    }
}
