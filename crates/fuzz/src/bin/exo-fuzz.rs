//! `exo-fuzz`: runs exo's fuzz targets with the seeded byte mutator (stable Rust), or writes
//! their seed corpus for libFuzzer. Normally started by `cargo xtask fuzz`.
//!
//! ```text
//! exo-fuzz run TARGET|all --for SECONDS [--seed N] [--findings DIR]
//! exo-fuzz seeds TARGET --out DIR
//! exo-fuzz replay TARGET FILE...
//! ```
//!
//! `run` prints one line per target: executions, rate, findings, the slowest input. A finding
//! (a panic, or a single allocation over [`ALLOCATION_LIMIT`] — the class of bug where a
//! damaged length field is believed) is saved to `DIR/TARGET/finding-<hash>` with its message
//! beside it, and the exit status is 1.

use exo_fuzz::mutator::{Rng, mutate};
use exo_fuzz::{TARGETS, Target, seeds::seeds, target};
use std::alloc::{GlobalAlloc, Layout, System};
use std::collections::hash_map::DefaultHasher;
use std::hash::{Hash, Hasher};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// Largest single allocation an input may cause (libFuzzer's `-malloc_limit_mb` in spirit):
/// no target needs more than a few MiB for inputs of at most 1 MiB.
const ALLOCATION_LIMIT: usize = 256 << 20;

/// The largest allocation requested since the last reset.
static LARGEST: AtomicUsize = AtomicUsize::new(0);

/// The system allocator, watching the size of each request.
struct Watch;

// SAFETY: every call is forwarded unchanged to the system allocator; the only addition is an
// atomic maximum, which allocates nothing.
unsafe impl GlobalAlloc for Watch {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        LARGEST.fetch_max(layout.size(), Ordering::Relaxed);
        // SAFETY: the caller's contract for `alloc` is passed on as it is.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` was allocated by `System` with `layout` (every allocation is).
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        LARGEST.fetch_max(layout.size(), Ordering::Relaxed);
        // SAFETY: as for `alloc`.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        LARGEST.fetch_max(new_size, Ordering::Relaxed);
        // SAFETY: as for `alloc`; `ptr` and `layout` come from this allocator.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: Watch = Watch;

/// The message of the last panic (the hook records it instead of printing it).
static PANIC: Mutex<String> = Mutex::new(String::new());

/// Findings saved per target and run (the first ones; the count goes on).
const MAX_FINDINGS: usize = 20;

/// Mutated inputs kept beside the seeds, for variety.
const KEPT: usize = 256;

struct Outcome {
    executions: u64,
    elapsed: Duration,
    findings: Vec<(PathBuf, String)>,
    slowest: Duration,
}

fn fuzz(t: &Target, budget: Duration, seed: u64, findings_dir: &Path) -> Outcome {
    let mut corpus = seeds(t.name);
    if corpus.is_empty() {
        corpus.push(Vec::new());
    }
    let seeds_len = corpus.len();
    let mut rng = Rng::new(seed ^ hash(t.name.as_bytes()));
    let start = Instant::now();
    let mut out = Outcome {
        executions: 0,
        elapsed: Duration::ZERO,
        findings: Vec::new(),
        slowest: Duration::ZERO,
    };
    // The seeds themselves first: they must pass.
    let mut queue: Vec<Vec<u8>> = corpus.clone();
    while start.elapsed() < budget {
        let input = queue.pop().unwrap_or_else(|| {
            // Three times in four from a seed: kept inputs drift towards the shallow ones
            // (cut before the magic, say) without coverage to tell them apart.
            let from = if rng.below(4) == 0 {
                rng.below(corpus.len())
            } else {
                rng.below(seeds_len)
            };
            let mut x = corpus[from].clone();
            mutate(&mut rng, &mut x, &corpus, t.dictionary);
            x
        });
        let began = Instant::now();
        LARGEST.store(0, Ordering::Relaxed);
        let result = std::panic::catch_unwind(|| (t.run)(&input));
        let largest = LARGEST.load(Ordering::Relaxed);
        let took = began.elapsed();
        out.slowest = out.slowest.max(took);
        out.executions += 1;
        let finding = match result {
            Err(_) => Some(PANIC.lock().map(|m| m.clone()).unwrap_or_default()),
            Ok(()) if largest > ALLOCATION_LIMIT => Some(format!(
                "an input of {} bytes made an allocation of {largest} bytes",
                input.len()
            )),
            Ok(()) => None,
        };
        if let Some(message) = finding {
            let known = out.findings.iter().any(|(_, m)| *m == message);
            if !known && out.findings.len() < MAX_FINDINGS {
                let path = save(findings_dir, t.name, &input, &message);
                out.findings.push((path, message));
            }
        } else if rng.below(64) == 0 {
            // Keep some variety; the seeds are never evicted.
            if corpus.len() < seeds_len + KEPT {
                corpus.push(input);
            } else {
                let i = seeds_len + rng.below(KEPT);
                corpus[i] = input;
            }
        }
    }
    out.elapsed = start.elapsed();
    out
}

fn hash(bytes: &[u8]) -> u64 {
    let mut h = DefaultHasher::new();
    bytes.hash(&mut h);
    h.finish()
}

fn save(dir: &Path, target: &str, input: &[u8], message: &str) -> PathBuf {
    let dir = dir.join(target);
    let _ = std::fs::create_dir_all(&dir);
    let path = dir.join(format!("finding-{:016x}", hash(input)));
    let _ = std::fs::write(&path, input);
    let _ = std::fs::write(path.with_extension("txt"), message);
    path
}

fn usage() -> ! {
    eprintln!(
        "usage:\n  exo-fuzz run TARGET|all --for SECONDS [--seed N] [--findings DIR]\n  \
         exo-fuzz seeds TARGET --out DIR\n  exo-fuzz replay TARGET FILE...\ntargets: {}",
        TARGETS
            .iter()
            .map(|t| t.name)
            .collect::<Vec<_>>()
            .join(", ")
    );
    std::process::exit(2);
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let flag = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .cloned()
    };
    match args.first().map(String::as_str) {
        Some("seeds") => {
            let (Some(name), Some(out)) = (args.get(1), flag("--out")) else {
                usage()
            };
            let out = PathBuf::from(out);
            if std::fs::create_dir_all(&out).is_err() {
                usage();
            }
            for (i, s) in seeds(name).iter().enumerate() {
                if let Err(e) = std::fs::write(out.join(format!("seed-{i}")), s) {
                    eprintln!("exo-fuzz: cannot write the seeds to {}: {e}", out.display());
                    std::process::exit(1);
                }
            }
        }
        Some("replay") => {
            let Some(t) = args.get(1).and_then(|n| target(n)) else {
                usage()
            };
            let mut bad = 0;
            for file in &args[2..] {
                let input = std::fs::read(file).unwrap_or_else(|e| {
                    eprintln!("exo-fuzz: {file}: {e}");
                    std::process::exit(2)
                });
                LARGEST.store(0, Ordering::Relaxed);
                let ok = std::panic::catch_unwind(|| (t.run)(&input)).is_ok();
                let largest = LARGEST.load(Ordering::Relaxed);
                let verdict = if !ok {
                    "PANIC"
                } else if largest > ALLOCATION_LIMIT {
                    "HUGE ALLOCATION"
                } else {
                    "ok"
                };
                println!("{file}: {verdict} (largest allocation {largest} bytes)");
                bad += usize::from(verdict != "ok");
            }
            if bad > 0 {
                std::process::exit(1);
            }
        }
        Some("run") => {
            let Some(name) = args.get(1) else { usage() };
            let Some(secs) = flag("--for").and_then(|s| s.parse::<f64>().ok()) else {
                usage()
            };
            if !(secs.is_finite() && secs > 0.0) {
                usage();
            }
            let seed = flag("--seed").and_then(|s| s.parse().ok()).unwrap_or(0);
            let findings_dir =
                PathBuf::from(flag("--findings").unwrap_or("target/fuzz/findings".into()));
            let chosen: Vec<&Target> = if name == "all" {
                TARGETS.iter().collect()
            } else {
                match target(name) {
                    Some(t) => vec![t],
                    None => usage(),
                }
            };
            std::panic::set_hook(Box::new(|info| {
                if let Ok(mut m) = PANIC.lock() {
                    *m = info.to_string();
                }
            }));
            let budget = Duration::from_secs_f64(secs / chosen.len() as f64);
            let mut found = 0;
            for t in chosen {
                let o = fuzz(t, budget, seed, &findings_dir);
                println!(
                    "{:<14} {:>9} executions in {:>6.1} s ({:>7.0}/s), {} finding(s), slowest input {:.1} ms",
                    t.name,
                    o.executions,
                    o.elapsed.as_secs_f64(),
                    o.executions as f64 / o.elapsed.as_secs_f64().max(1e-9),
                    o.findings.len(),
                    o.slowest.as_secs_f64() * 1e3
                );
                for (path, message) in &o.findings {
                    println!(
                        "  finding {}: {}",
                        path.display(),
                        message.lines().next().unwrap_or("")
                    );
                }
                found += o.findings.len();
            }
            if found > 0 {
                std::process::exit(1);
            }
        }
        _ => usage(),
    }
}
