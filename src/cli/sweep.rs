//! `kilobots sweep`: a run as N slices for a batch scheduler. It resolves
//! the config once (so that every slice runs the same one) and writes
//! ready scripts into OUT/sweep/: one that runs or continues a slice, the
//! merge, and the scheduler's own, a Slurm job array with the merge as a
//! dependent job, or a GNU parallel line for one many-core machine.

use kilobot_evolve::exit::{BadArgument, Failure};
use kilobot_evolve::{ExperimentConfig, Overrides, Setting};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Which scheduler the scripts are for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Scheduler {
    /// A Slurm job array (`sbatch --array`), requeue-safe, and the merge as a job depending on it.
    Slurm,
    /// GNU parallel on this machine, then the merge.
    Parallel,
}

#[derive(clap::Args, Debug)]
pub struct SweepArgs {
    /// A preset name or a YAML config file, as `kilobots evolve` takes it.
    pub experiment: String,
    /// Setting(s) to run (default: the preset's list).
    #[arg(long = "setting", short = 's', value_delimiter = ',')]
    pub settings: Vec<Setting>,
    #[command(flatten)]
    pub overrides: Overrides,
    /// How many slices (jobs) the run's (setting, trial) pairs are shared among.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=100_000))]
    pub slices: u64,
    /// The scheduler to write the scripts for.
    #[arg(long, value_enum)]
    pub emit: Scheduler,
    /// The run's folder: the merged run goes here, the slices into
    /// OUT/parts/, the scripts and logs into OUT/sweep/ (default:
    /// results/NAME).
    #[arg(long, short = 'o')]
    pub out: Option<PathBuf>,
    /// Threads of each slice (Slurm: its --cpus-per-task).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..=1024))]
    pub jobs_per_slice: u64,
    /// GNU parallel: slices at once (default: the cores over --jobs-per-slice).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    pub parallel: Option<u64>,
    /// What the merge records into OUT/bag, as `kilobots evolve --record`.
    #[arg(long, default_value = "final")]
    pub record: kilobot_bag::RecordMode,
}

fn write(path: &Path, text: &str, executable: bool) -> Result<(), Failure> {
    let failed =
        |e: std::io::Error| Failure::usage(BadArgument::new("--out", format!("cannot write {}: {e}", path.display())));
    std::fs::write(path, text).map_err(failed)?;
    if executable {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o755)).map_err(failed)?;
    }
    Ok(())
}

/// A path as a shell word: single-quoted.
fn quoted(p: &Path) -> String {
    format!("'{}'", p.display().to_string().replace('\'', r"'\''"))
}

pub fn sweep(mut args: SweepArgs) -> Result<ExitCode, Failure> {
    args.overrides.settings = std::mem::take(&mut args.settings);
    let cfg = ExperimentConfig::resolve(&args.experiment, &args.overrides).map_err(Failure::usage)?;
    let pairs = cfg.trial_order().len();
    let slices = args.slices as usize;
    if slices > pairs {
        let why = format!("{slices} slices for {pairs} (setting, trial) pairs: at most {pairs}, one pair each");
        return Err(Failure::usage(BadArgument::new("--slices", why)));
    }
    let out = args.out.clone().unwrap_or_else(|| PathBuf::from("results").join(&cfg.name));
    super::check_out(&out)?;
    let dir = out.join("sweep");
    std::fs::create_dir_all(dir.join("logs"))
        .map_err(|e| Failure::usage(BadArgument::new("--out", format!("cannot create {}: {e}", dir.display()))))?;
    // Absolute paths: a scheduler runs the scripts from wherever it likes.
    let out = out.canonicalize().map_err(|e| Failure::runtime(format!("{}: {e}", out.display())))?;
    let dir = out.join("sweep");
    let exe = std::env::current_exe().map_err(|e| Failure::runtime(format!("finding the kilobots binary: {e}")))?;
    let config = dir.join("config.yaml");
    let header = format!(
        "# The resolved config every slice of this sweep runs (config hash {}).\n{}",
        cfg.config_hash(),
        cfg.to_yaml()
    );
    write(&config, &header, false)?;
    let parts: Vec<String> = (0..slices).map(|i| quoted(&out.join("parts").join(format!("slice-{i}")))).collect();
    let kilobots = format!("KILOBOTS=${{KILOBOTS:-{}}}", quoted(&exe));
    let slice_sh = format!(
        r#"#!/usr/bin/env bash
# Slice I of {slices} of the run {name} (kilobots sweep): runs it, or
# continues it where it stopped (a kill, a requeue) from its checkpoints.
#   {dir}/slice.sh I [JOBS]
set -euo pipefail
{kilobots}
i=$1
jobs=${{2:-{jobs}}}
part={parts}/slice-$i
if [ -f "$part/checkpoints/run.yaml" ]; then
  exec "$KILOBOTS" evolve --resume "$part" --jobs "$jobs"
fi
exec "$KILOBOTS" evolve {config} --trial-slice "$i/{slices}" --out "$part" --jobs "$jobs"
"#,
        name = cfg.name,
        dir = dir.display(),
        jobs = args.jobs_per_slice,
        parts = quoted(&out.join("parts")),
        config = quoted(&config),
    );
    write(&dir.join("slice.sh"), &slice_sh, true)?;
    let merge_sh = format!(
        r#"#!/usr/bin/env bash
# Joins the {slices} slices of {name} into {out}: what one run writes.
set -euo pipefail
{kilobots}
exec "$KILOBOTS" merge --record {record} --out {out_q} \
  {parts}
"#,
        name = cfg.name,
        out = out.display(),
        out_q = quoted(&out),
        record = args.record,
        parts = parts.join(" \\\n  "),
    );
    write(&dir.join("merge.sh"), &merge_sh, true)?;
    let slice = quoted(&dir.join("slice.sh"));
    let merge = quoted(&dir.join("merge.sh"));
    let logs = dir.join("logs");
    let first = match args.emit {
        Scheduler::Slurm => {
            let array = format!(
                r#"#!/usr/bin/env bash
# The {slices} slices of {name} as a Slurm job array; a task that is
# requeued or killed continues from its checkpoints.
#SBATCH --job-name=kilobots-{name}
#SBATCH --array=0-{last}
#SBATCH --cpus-per-task={jobs}
#SBATCH --requeue
#SBATCH --open-mode=append
#SBATCH --output={logs}/slice-%a.log
exec {slice} "$SLURM_ARRAY_TASK_ID" "${{SLURM_CPUS_PER_TASK:-{jobs}}}"
"#,
                name = cfg.name,
                last = slices - 1,
                jobs = args.jobs_per_slice,
                logs = logs.display(),
            );
            write(&dir.join("array.sbatch"), &array, false)?;
            let merge_job = format!(
                r#"#!/usr/bin/env bash
# The merge of {name}'s slices, once every task of the array has ended well.
#SBATCH --job-name=kilobots-{name}-merge
#SBATCH --cpus-per-task={jobs}
#SBATCH --output={logs}/merge.log
exec {merge}
"#,
                name = cfg.name,
                jobs = args.jobs_per_slice,
                logs = logs.display(),
            );
            write(&dir.join("merge.sbatch"), &merge_job, false)?;
            let submit = format!(
                r#"#!/usr/bin/env bash
# Submits the array of {slices} slices, then the merge depending on it.
set -euo pipefail
array=$(sbatch --parsable {array})
merge=$(sbatch --parsable --dependency=afterok:"${{array%%;*}}" {merge_job})
echo "submitted the slices as job ${{array%%;*}} and the merge as job ${{merge%%;*}}; logs in {logs}"
"#,
                array = quoted(&dir.join("array.sbatch")),
                merge_job = quoted(&dir.join("merge.sbatch")),
                logs = logs.display(),
            );
            write(&dir.join("submit.sh"), &submit, true)?;
            dir.join("submit.sh")
        }
        Scheduler::Parallel => {
            let at_once = args.parallel.unwrap_or_else(|| {
                let cores = std::thread::available_parallelism().map(|n| n.get() as u64).unwrap_or(1);
                (cores / args.jobs_per_slice).max(1)
            });
            let run = format!(
                r#"#!/usr/bin/env bash
# The {slices} slices of {name}, {at_once} at a time with GNU parallel
# (run it again after a stop: each slice continues from its checkpoints),
# then the merge.
set -euo pipefail
parallel --jobs {at_once} --halt now,fail=1 --line-buffer {slice} {{}} ::: $(seq 0 {last})
exec {merge}
"#,
                name = cfg.name,
                last = slices - 1,
            );
            write(&dir.join("run.sh"), &run, true)?;
            dir.join("run.sh")
        }
    };
    println!("wrote {}: run {} ({} slices of {} trials)", dir.display(), first.display(), slices, pairs);
    Ok(ExitCode::SUCCESS)
}
