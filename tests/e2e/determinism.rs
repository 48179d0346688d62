//! Same file and seed → the same run, byte for byte; another seed → another run.

use crate::util::*;

/// Runs `easyrobots sim examples/chase.xml` for 2 s with a seed and returns the trace bytes.
fn trace(seed: u64) -> Vec<u8> {
    let out_file = TempFile::new(&format!("seed{seed}.jsonl"));
    let chase = example("chase.xml");
    let out = easyrobots([
        "sim".as_ref(),
        chase.as_os_str(),
        "--for".as_ref(),
        "2s".as_ref(),
        "--seed".as_ref(),
        seed.to_string().as_ref(),
        "--trace".as_ref(),
        out_file.path().as_os_str(),
    ] as [&std::ffi::OsStr; 8]);
    assert_eq!(out.status.code(), Some(0), "{}", describe(&out));
    std::fs::read(out_file.path()).expect("the trace was written")
}

#[test]
fn the_same_seed_gives_the_same_trace_byte_for_byte() {
    let a = trace(7);
    let b = trace(7);
    assert!(!a.is_empty());
    // 2 s with a simulation step of at most MAX_STEP (20 ms): at least 100 frames.
    let at_least = (2.0 / easyrobots_sim::MAX_STEP.as_secs_f64()).floor() as usize;
    assert!(a.iter().filter(|&&c| c == b'\n').count() >= at_least);
    assert!(a == b, "two runs with seed 7 differ");
}

#[test]
fn another_seed_gives_another_trace() {
    let a = trace(7);
    let c = trace(8);
    assert!(
        a != c,
        "seeds 7 and 8 gave the same trace: the seed does not reach the noise"
    );
}
