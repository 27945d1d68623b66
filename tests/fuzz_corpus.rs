//! Replays the fuzzers' inputs through the decoders they fuzz: every file
//! under `fuzz/seeds/<target>/` (made from real inputs by kilobot_fuzz's
//! `seeds` example), `fuzz/corpus/<target>/` (what libFuzzer kept as it
//! explored, `benches/fuzz.sh`) and `fuzz/regressions/<target>/` (each
//! input a fuzzer once broke a decoder with, kept after the fix) goes
//! through `kilobot_fuzz`'s function for `<target>`, which must return.

use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz")
}

/// The files of `dir`, sorted (none if it does not exist).
fn files(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = match std::fs::read_dir(dir) {
        Ok(entries) => entries.map(|e| e.unwrap().path()).filter(|p| p.is_file()).collect(),
        Err(_) => Vec::new(),
    };
    files.sort();
    files
}

#[test]
fn every_corpus_and_regression_input_is_decoded_without_a_panic() {
    for (target, decode) in kilobot_fuzz::TARGETS {
        let seeds = files(&root().join("seeds").join(target));
        let corpus = files(&root().join("corpus").join(target));
        let regressions = files(&root().join("regressions").join(target));
        assert!(!corpus.is_empty(), "fuzz/corpus/{target} is empty: run benches/fuzz.sh");
        for path in seeds.iter().chain(&corpus).chain(&regressions) {
            let bytes = std::fs::read(path).unwrap();
            let replayed = std::panic::catch_unwind(|| decode(&bytes));
            assert!(replayed.is_ok(), "{target}: {} panics the decoder", path.display());
        }
        println!("{target}: {} seeds, {} corpus inputs, {} regressions", seeds.len(), corpus.len(), regressions.len());
    }
}

/// The committed seeds are the ones `kilobot_fuzz::seeds` makes now: a
/// wire type or preset that changed has its seed written again.
#[test]
fn the_committed_seeds_are_todays() {
    for (target, _) in kilobot_fuzz::TARGETS {
        for (name, bytes) in kilobot_fuzz::seeds(target) {
            let path = root().join("seeds").join(target).join(format!("seed-{name}"));
            let committed = std::fs::read(&path).unwrap_or_default();
            assert!(
                committed == bytes,
                "{} differs from its seed today: cargo run --release -p kilobot_fuzz --example seeds",
                path.display()
            );
        }
    }
}
