//! Writes every target's seeds (`kilobot_fuzz::seeds`) into
//! `DIR/<target>/` (default `fuzz/seeds`), which the fuzzer starts from.
//!
//!     cargo run --release -p kilobot_fuzz --example seeds [DIR]

use std::path::PathBuf;

fn main() -> std::io::Result<()> {
    let root = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "fuzz/seeds".into()));
    for (target, _) in kilobot_fuzz::TARGETS {
        let dir = root.join(target);
        std::fs::create_dir_all(&dir)?;
        let seeds = kilobot_fuzz::seeds(target);
        for (name, bytes) in &seeds {
            std::fs::write(dir.join(format!("seed-{name}")), bytes)?;
        }
        println!("{}: {} seeds", dir.display(), seeds.len());
    }
    Ok(())
}
