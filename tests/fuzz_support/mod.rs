//! The harness of the `tests/fuzz_*.rs` targets: seeded structure-aware mutation
//! fuzzing on stable Rust (cargo-fuzz needs nightly).
//!
//! Each target draws `FUZZ_CASES` inputs (default 5000; `scripts/fuzz.sh N` sets it)
//! from its own seeded generator — case `i` of target `t` is reproducible from
//! `FUZZ_SEED` (default 0), `t` and `i` alone — and checks, per case:
//! * no panic (`catch_unwind`; the message and the input are reported);
//! * bounded time: at most [`Target::max_case_time`] (a hang aborts the binary after
//!   [`HANG_LIMIT`] with the case named);
//! * no huge allocation: no single allocation above [`Target::max_alloc`] bytes (a
//!   counting global allocator), so a length field cannot make the code reserve
//!   gigabytes;
//! * the target's own property (a rejection is an `Err` whose message names what was
//!   wrong; accepted values are finite, …), returned as `Err(violation)`.
//!
//! `FUZZ_SHOW_ALL=1` prints every failure as it happens (the summary shows five).
#![allow(dead_code)] // each target uses part of it

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::{Cell, RefCell};
use std::fmt::Debug;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Once;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Counts the largest single allocation of the current thread.
pub struct TrackingAllocator;

thread_local! {
    static LARGEST: Cell<usize> = const { Cell::new(0) };
    static IN_CASE: Cell<bool> = const { Cell::new(false) };
    static PANIC: RefCell<Option<String>> = const { RefCell::new(None) };
}

fn note(size: usize) {
    let _ = LARGEST.try_with(|l| {
        if size > l.get() {
            l.set(size);
        }
    });
}

// SAFETY: forwards to `System`; the bookkeeping touches only a const-initialised
// thread-local `Cell` (no allocation, no reentrancy).
unsafe impl GlobalAlloc for TrackingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note(layout.size());
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note(layout.size());
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note(new_size);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOCATOR: TrackingAllocator = TrackingAllocator;

/// A case running longer than this aborts the test binary (a hang).
pub const HANG_LIMIT: Duration = Duration::from_secs(60);

/// A temporary folder for inputs that must be files, in memory where `/dev/shm` is a
/// tmpfs: a disk write per case would be most of the case's time.
#[must_use]
pub fn scratch_dir() -> tempfile::TempDir {
    tempfile::tempdir_in("/dev/shm")
        .or_else(|_| tempfile::tempdir())
        .expect("a temporary folder")
}

/// Cases per target: `FUZZ_CASES`, default 5000.
#[must_use]
pub fn cases() -> usize {
    std::env::var("FUZZ_CASES")
        .ok()
        .and_then(|v| v.trim().parse().ok())
        .unwrap_or(5000)
}

/// The base seed: `FUZZ_SEED`, default 0.
#[must_use]
pub fn base_seed() -> u64 {
    std::env::var("FUZZ_SEED")
        .ok()
        .and_then(|v| v.trim().parse().ok())
        .unwrap_or(0)
}

/// The generator of case `case` of target `name`.
#[must_use]
pub fn case_rng(name: &str, case: usize) -> ChaCha8Rng {
    // FNV-1a of the name: stable across runs and platforms.
    let h = name.bytes().fold(0xcbf2_9ce4_8422_2325_u64, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3)
    });
    let mut rng = ChaCha8Rng::seed_from_u64(h ^ base_seed());
    rng.set_stream(case as u64);
    rng
}

/// What a case's check found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// The input was accepted.
    Accepted,
    /// The input was rejected with an error (already checked by the target).
    Rejected,
}

/// A fuzz target's limits.
#[derive(Debug, Clone)]
pub struct Target {
    /// Its name (reports, seeds).
    pub name: &'static str,
    /// Largest single allocation allowed (bytes).
    pub max_alloc: usize,
    /// Longest a case may take.
    pub max_case_time: Duration,
}

impl Target {
    /// A target allowing 64 MiB allocations and 2 s per case.
    #[must_use]
    pub fn new(name: &'static str) -> Self {
        Self {
            name,
            max_alloc: 64 << 20,
            max_case_time: Duration::from_secs(2),
        }
    }
}

/// Per-target counts, printed at the end.
#[derive(Debug, Default, Clone, Copy)]
pub struct Stats {
    /// Cases run.
    pub cases: usize,
    /// Accepted inputs.
    pub accepted: usize,
    /// Rejected inputs.
    pub rejected: usize,
    /// The slowest case.
    pub slowest: Duration,
    /// The largest allocation seen.
    pub largest_alloc: usize,
}

fn install_panic_hook() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let default = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if IN_CASE.with(Cell::get) {
                let at = info
                    .location()
                    .map(|l| format!(" at {}:{}", l.file(), l.line()))
                    .unwrap_or_default();
                let message = info
                    .payload()
                    .downcast_ref::<&str>()
                    .map(|s| (*s).to_owned())
                    .or_else(|| info.payload().downcast_ref::<String>().cloned())
                    .unwrap_or_default();
                PANIC.with(|p| *p.borrow_mut() = Some(format!("{message}{at}")));
            } else {
                default(info);
            }
        }));
    });
}

/// Aborts the process when the case marked in `started` (ms since `epoch`, 0 = none)
/// runs longer than [`HANG_LIMIT`].
fn watchdog(
    name: &'static str,
    epoch: Instant,
    started: &'static AtomicU64,
    case: &'static AtomicU64,
) {
    std::thread::spawn(move || {
        loop {
            std::thread::sleep(Duration::from_millis(500));
            let at = started.load(Ordering::Relaxed);
            if at == u64::MAX {
                return;
            }
            let now = epoch.elapsed().as_millis() as u64;
            if at != 0 && now.saturating_sub(at) > HANG_LIMIT.as_millis() as u64 {
                eprintln!(
                    "fuzz target {name}: case {} runs longer than {HANG_LIMIT:?}: a hang \
                     (reproduce with FUZZ_SEED={})",
                    case.load(Ordering::Relaxed),
                    base_seed()
                );
                std::process::abort();
            }
        }
    });
}

/// Runs `cases()` cases of `target`: `generate` draws an input, `check` runs the code
/// under test on it and checks the target's property. Panics at the end, listing the
/// first failures (case index, what, the input), if any case failed.
pub fn run<I: Debug>(
    target: &Target,
    mut generate: impl FnMut(&mut ChaCha8Rng) -> I,
    check: impl Fn(&I) -> Result<Outcome, String>,
) -> Stats {
    install_panic_hook();
    let started: &'static AtomicU64 = Box::leak(Box::new(AtomicU64::new(0)));
    let current: &'static AtomicU64 = Box::leak(Box::new(AtomicU64::new(0)));
    let epoch = Instant::now();
    watchdog(target.name, epoch, started, current);
    let mut stats = Stats::default();
    let mut failures: Vec<String> = Vec::new();
    let n = cases();
    for case in 0..n {
        let mut rng = case_rng(target.name, case);
        let input = generate(&mut rng);
        LARGEST.with(|l| l.set(0));
        PANIC.with(|p| p.borrow_mut().take());
        current.store(case as u64, Ordering::Relaxed);
        started.store(epoch.elapsed().as_millis() as u64 + 1, Ordering::Relaxed);
        IN_CASE.with(|c| c.set(true));
        let t0 = Instant::now();
        let result = catch_unwind(AssertUnwindSafe(|| check(&input)));
        let elapsed = t0.elapsed();
        IN_CASE.with(|c| c.set(false));
        started.store(0, Ordering::Relaxed);
        let largest = LARGEST.with(Cell::get);
        stats.cases += 1;
        stats.slowest = stats.slowest.max(elapsed);
        stats.largest_alloc = stats.largest_alloc.max(largest);
        let show_all = std::env::var_os("FUZZ_SHOW_ALL").is_some();
        let mut fail = |what: String| {
            if show_all {
                eprintln!("fuzz target {} case {case}: {what}", target.name);
            }
            if failures.len() < 5 {
                let mut shown = format!("{input:?}");
                if shown.len() > 600 {
                    let mut cut = 600;
                    while !shown.is_char_boundary(cut) {
                        cut -= 1;
                    }
                    shown.truncate(cut);
                    shown.push('…');
                }
                failures.push(format!("case {case}: {what}\n  input: {shown}"));
            } else {
                failures.push(String::new());
            }
        };
        match result {
            Ok(Ok(Outcome::Accepted)) => stats.accepted += 1,
            Ok(Ok(Outcome::Rejected)) => stats.rejected += 1,
            Ok(Err(violation)) => fail(format!("property violated: {violation}")),
            Err(_) => {
                let message = PANIC.with(|p| p.borrow_mut().take()).unwrap_or_default();
                fail(format!("panicked: {message}"));
            }
        }
        if elapsed > target.max_case_time {
            fail(format!("took {elapsed:?} (> {:?})", target.max_case_time));
        }
        if largest > target.max_alloc {
            fail(format!(
                "allocated {largest} bytes at once (> {})",
                target.max_alloc
            ));
        }
    }
    started.store(u64::MAX, Ordering::Relaxed);
    eprintln!(
        "fuzz target {}: {} cases (FUZZ_SEED={}), {} accepted, {} rejected, {} failed; \
         slowest case {:?}, largest allocation {} bytes",
        target.name,
        stats.cases,
        base_seed(),
        stats.accepted,
        stats.rejected,
        failures.len(),
        stats.slowest,
        stats.largest_alloc
    );
    if !failures.is_empty() {
        let total = failures.len();
        let shown: Vec<&String> = failures.iter().filter(|f| !f.is_empty()).collect();
        panic!(
            "fuzz target {}: {total} of {n} cases failed (FUZZ_SEED={}); first ones:\n{}",
            target.name,
            base_seed(),
            shown
                .iter()
                .map(|s| s.as_str())
                .collect::<Vec<_>>()
                .join("\n")
        );
    }
    stats
}

/// Checks that an error message is not empty and contains one of `names` (the field,
/// record, joint, frame… it should name); `Err` describing the violation otherwise.
pub fn names_one_of(message: &str, names: &[&str]) -> Result<Outcome, String> {
    if message.trim().is_empty() {
        return Err("empty error message".into());
    }
    if names.iter().any(|n| !n.is_empty() && message.contains(n)) {
        Ok(Outcome::Rejected)
    } else {
        Err(format!("error message names none of {names:?}: {message}"))
    }
}

/// Values that break number handling: NaN, infinities, huge, tiny, signed zero, not
/// numbers at all, as text.
pub const NASTY_NUMBERS: &[&str] = &[
    "nan",
    "NaN",
    "-nan",
    "inf",
    "-inf",
    "infinity",
    "1e308",
    "-1e308",
    "1e309",
    "-1e309",
    "1.7976931348623157e308",
    "4.9e-324",
    "1e-320",
    "0",
    "-0",
    "-1",
    "1e19",
    "18446744073709551616",
    "",
    " ",
    "abc",
    "0x10",
    "1,2",
    "1 2",
    "--1",
    "+",
    ".",
    "e5",
    "1e",
    "١",
    "½",
];

/// A random nasty number text, or a random float.
pub fn nasty_number(rng: &mut impl RngExt) -> String {
    if rng.random_bool(0.7) {
        NASTY_NUMBERS[rng.random_range(0..NASTY_NUMBERS.len())].to_owned()
    } else {
        let exp = rng.random_range(-30..30);
        format!("{}", rng.random_range(-10.0..10.0) * 10f64.powi(exp))
    }
}

/// A random nasty `f64`.
pub fn nasty_f64(rng: &mut impl RngExt) -> f64 {
    const VALUES: [f64; 12] = [
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::MAX,
        f64::MIN,
        f64::MIN_POSITIVE,
        5e-324,
        0.0,
        -0.0,
        1e300,
        -1e300,
        1.0,
    ];
    if rng.random_bool(0.5) {
        VALUES[rng.random_range(0..VALUES.len())]
    } else {
        rng.random_range(-10.0..10.0)
    }
}

/// Little-endian `u32` values that break length fields.
pub fn nasty_u32(rng: &mut impl RngExt, len: usize) -> u32 {
    let len = u32::try_from(len).unwrap_or(u32::MAX);
    match rng.random_range(0..8) {
        0 => 0,
        1 => 1,
        2 => u32::MAX,
        3 => 0x7fff_ffff,
        4 => 0x8000_0000,
        5 => len,
        6 => len.wrapping_add(rng.random_range(0..16)),
        _ => rng.random(),
    }
}

/// One to four byte-level mutations of `bytes`: bit flips, byte sets, `u32` length
/// values, insertions, deletions, duplications, truncation.
pub fn mutate_bytes(rng: &mut impl RngExt, bytes: &mut Vec<u8>) {
    for _ in 0..rng.random_range(1..=4) {
        if bytes.is_empty() {
            bytes.push(rng.random());
            continue;
        }
        let len = bytes.len();
        let at = rng.random_range(0..len);
        match rng.random_range(0..8) {
            0 => bytes[at] ^= 1 << rng.random_range(0..8),
            1 => bytes[at] = [0, 0xff, 0x7f, 0x80, rng.random()][rng.random_range(0..5)],
            2 => {
                let v = nasty_u32(rng, len - at).to_le_bytes();
                for (i, b) in v.iter().enumerate() {
                    if let Some(slot) = bytes.get_mut(at + i) {
                        *slot = *b;
                    }
                }
            }
            3 => {
                let n = rng.random_range(1..=16);
                let junk: Vec<u8> = (0..n).map(|_| rng.random()).collect();
                bytes.splice(at..at, junk);
            }
            4 => {
                let end = (at + rng.random_range(1..=64)).min(len);
                bytes.drain(at..end);
            }
            5 => {
                let end = (at + rng.random_range(1..=64)).min(len);
                let copy = bytes[at..end].to_vec();
                let to = rng.random_range(0..=bytes.len());
                bytes.splice(to..to, copy);
            }
            6 => bytes.truncate(at),
            _ => {
                let other = rng.random_range(0..len);
                bytes.swap(at, other);
            }
        }
    }
}
