//! No run is lost: the output folder of a run, locked while it runs, and
//! its checkpoints, from which `--resume` continues.
//!
//! A run's folder holds `checkpoints/run.yaml` (the resolved config,
//! written atomically: a temporary file, fsync, rename) and one journal per
//! trial, `checkpoints/<setting>_trial<NN>.log`: a line per finished
//! generation with its `generations.csv` row and the fitness its population
//! scored. That is the whole state of a trial: the GA, rebuilt from its seed
//! and told those fitness values in order, is bit for bit the GA that
//! produced them (its populations are checked against the rows' mean motor
//! speeds on the way). A line is written (and flushed to the system) as
//! soon as its generation is done, and synced to disk every
//! `--checkpoint-every` generations; a line cut short by a kill is dropped
//! on resume, and its generation is run again. `generations.csv` grows row
//! by row as generations finish, in the order they finish; the final write
//! puts it in (setting, trial, generation) order.
//!
//! The folder is locked (`.lock`, an exclusive `flock` holding the owner's
//! pid) for as long as a run writes into it, so a second run on the same
//! folder refuses at once, naming the first.

use kilobot_evolve::{EvolveError, ExperimentConfig, FinishedGeneration, GenerationRecord, Journal, Setting, Slice};
use std::collections::BTreeMap;
use std::fs::{File, OpenOptions};
use std::io::{self, Read, Seek, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The flags about a run's folder, for every binary that writes one.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct FolderArgs {
    /// Continue the run whose checkpoints DIR holds (with its config, into DIR).
    #[arg(long, value_name = "DIR", conflicts_with = "force")]
    pub resume: Option<PathBuf>,
    /// Replace what the output folder holds, even a run of another config.
    #[arg(long)]
    pub force: bool,
    /// Sync each trial's checkpoint to disk every N generations (1: every
    /// generation; a killed process loses nothing either way, a power cut
    /// up to N generations per trial).
    #[arg(long, value_name = "N", default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..))]
    pub checkpoint_every: u64,
}

impl FolderArgs {
    pub fn mode(&self) -> OpenMode {
        match (&self.resume, self.force) {
            (Some(_), _) => OpenMode::Resume,
            (None, true) => OpenMode::Force,
            (None, false) => OpenMode::Fresh,
        }
    }
}

/// How a run treats a folder that already holds something.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OpenMode {
    /// A new run: refused if the folder holds a run of another config.
    Fresh,
    /// A new run that first clears what it would write, whatever was there.
    Force,
    /// Continue the run the folder's checkpoints hold.
    Resume,
}

/// Why a run's folder cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum FolderError {
    #[error("--out: {} is not writable: {source}", path.display())]
    NotWritable { path: PathBuf, source: io::Error },
    #[error("--out: another run ({owner}) is writing into {}; wait for it or choose another folder", path.display())]
    Locked { path: PathBuf, owner: String },
    #[error(
        "--out: {} holds a run of another config (config hash {found}, this one {ours}); use --force to replace it or --resume to continue it",
        path.display()
    )]
    OtherConfig { path: PathBuf, found: String, ours: String },
    #[error("--resume: {} holds no checkpoints (no checkpoints/run.yaml): nothing to resume", .0.display())]
    NothingToResume(PathBuf),
    #[error("--resume: {}: {source}", path.display())]
    BadConfig { path: PathBuf, source: kilobot_evolve::LoadError },
    #[error("{}: {source}", path.display())]
    Io { path: PathBuf, source: io::Error },
    #[error("{}: not a slice I/N: {why}", path.display())]
    BadSlice { path: PathBuf, why: String },
}

fn io_at(path: &Path) -> impl FnOnce(io::Error) -> FolderError + '_ {
    move |source| FolderError::Io { path: path.to_path_buf(), source }
}

/// What a run writes into its folder, which `--force` clears.
const RUN_OUTPUTS: [&str; 7] =
    ["config.yaml", "generations.csv", "report.md", "populations", "figures", "bag", "checkpoints"];

/// A run's output folder, locked for as long as this value lives.
pub struct RunFolder {
    dir: PathBuf,
    _lock: File,
}

impl RunFolder {
    /// The config of the run whose checkpoints `dir` holds.
    pub fn resumed_config(dir: &Path) -> Result<ExperimentConfig, FolderError> {
        let path = dir.join("checkpoints").join("run.yaml");
        if !path.exists() {
            return Err(FolderError::NothingToResume(dir.to_path_buf()));
        }
        let text = std::fs::read_to_string(&path).map_err(io_at(&path))?;
        ExperimentConfig::from_yaml(&text, &path.display().to_string())
            .map_err(|source| FolderError::BadConfig { path, source })
    }

    /// Opens `dir` for a run of `cfg`: creates it, proves it writable by
    /// taking its lock, and checks what it holds against `mode`. Nothing
    /// has run yet when this fails.
    pub fn open(dir: &Path, cfg: &ExperimentConfig, mode: OpenMode) -> Result<RunFolder, FolderError> {
        let not_writable = |source| FolderError::NotWritable { path: dir.to_path_buf(), source };
        std::fs::create_dir_all(dir).map_err(not_writable)?;
        let lock_path = dir.join(".lock");
        let mut lock = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&lock_path)
            .map_err(not_writable)?;
        if let Err(e) = lock.try_lock() {
            let mut owner = String::new();
            let _ = lock.read_to_string(&mut owner);
            let owner = match (e, owner.trim()) {
                (std::fs::TryLockError::WouldBlock, "") => "pid unknown".to_string(),
                (std::fs::TryLockError::WouldBlock, pid) => format!("pid {pid}"),
                (std::fs::TryLockError::Error(e), _) => return Err(not_writable(e)),
            };
            return Err(FolderError::Locked { path: dir.to_path_buf(), owner });
        }
        lock.set_len(0).map_err(io_at(&lock_path))?;
        lock.seek(io::SeekFrom::Start(0)).map_err(io_at(&lock_path))?;
        write!(lock, "{}", std::process::id()).map_err(io_at(&lock_path))?;
        lock.flush().map_err(io_at(&lock_path))?;
        let folder = RunFolder { dir: dir.to_path_buf(), _lock: lock };
        match mode {
            OpenMode::Resume => {
                let found = RunFolder::resumed_config(dir)?;
                if found.config_hash() != cfg.config_hash() {
                    let (found, ours) = (found.config_hash(), cfg.config_hash());
                    return Err(FolderError::OtherConfig { path: dir.to_path_buf(), found, ours });
                }
            }
            OpenMode::Fresh => {
                if let Some(found) = folder.config_hash_found()?
                    && found != cfg.config_hash()
                {
                    return Err(FolderError::OtherConfig { path: dir.to_path_buf(), found, ours: cfg.config_hash() });
                }
                folder.clear(&["checkpoints", "generations.csv"])?;
            }
            OpenMode::Force => folder.clear(&RUN_OUTPUTS)?,
        }
        let checkpoints = dir.join("checkpoints");
        std::fs::create_dir_all(&checkpoints).map_err(io_at(&checkpoints))?;
        if mode != OpenMode::Resume {
            write_atomically(&checkpoints.join("run.yaml"), cfg.to_yaml().as_bytes())?;
        }
        Ok(folder)
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The slice of the run whose checkpoints `dir` holds (`None`: the whole run).
    pub fn slice_of(dir: &Path) -> Result<Option<Slice>, FolderError> {
        let path = dir.join("checkpoints").join(SLICE_FILE);
        match std::fs::read_to_string(&path) {
            Ok(text) => text.trim().parse().map(Some).map_err(|why| FolderError::BadSlice { path, why }),
            Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(None),
            Err(e) => Err(FolderError::Io { path, source: e }),
        }
    }

    /// Records that this folder runs `slice` of its run (nothing for the whole run).
    pub fn mark_slice(&self, slice: Option<Slice>) -> Result<(), FolderError> {
        match slice {
            Some(s) => write_atomically(&self.dir.join("checkpoints").join(SLICE_FILE), format!("{s}\n").as_bytes()),
            None => Ok(()),
        }
    }

    /// Copies a trial's checkpoint from another folder into this one's.
    pub fn adopt(&self, trial: &TrialCheckpoint) -> Result<(), FolderError> {
        let to = self.dir.join("checkpoints").join(journal_name(trial.setting, trial.trial));
        std::fs::copy(&trial.path, &to).map_err(io_at(&to))?;
        Ok(())
    }

    /// The config hash of what the folder holds (its checkpoints, else its config.yaml).
    fn config_hash_found(&self) -> Result<Option<String>, FolderError> {
        for path in [self.dir.join("checkpoints").join("run.yaml"), self.dir.join("config.yaml")] {
            if path.exists() {
                let text = std::fs::read_to_string(&path).map_err(io_at(&path))?;
                // A folder whose config no longer loads is another config as far as this run is concerned.
                let hash =
                    ExperimentConfig::from_yaml(&text, "").map_or_else(|_| "unreadable".into(), |c| c.config_hash());
                return Ok(Some(hash));
            }
        }
        Ok(None)
    }

    fn clear(&self, names: &[&str]) -> Result<(), FolderError> {
        for name in names {
            let path = self.dir.join(name);
            let gone = if path.is_dir() { std::fs::remove_dir_all(&path) } else { std::fs::remove_file(&path) };
            match gone {
                Err(e) if e.kind() != io::ErrorKind::NotFound => return Err(FolderError::Io { path, source: e }),
                _ => {}
            }
        }
        Ok(())
    }

    /// The journal of this folder's run, reading back what an earlier run
    /// finished; syncs to disk every `every` generations of a trial.
    pub fn journal(&self, every: usize) -> Result<FileJournal, FolderError> {
        FileJournal::open(&self.dir, every.max(1))
    }
}

/// Writes `path` so that it is either the old file or the whole new one.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), FolderError> {
    let tmp = path.with_extension("tmp");
    let mut f = File::create(&tmp).map_err(io_at(&tmp))?;
    f.write_all(bytes).map_err(io_at(&tmp))?;
    f.sync_all().map_err(io_at(&tmp))?;
    std::fs::rename(&tmp, path).map_err(io_at(path))?;
    if let Some(parent) = path.parent() {
        File::open(parent).and_then(|d| d.sync_all()).map_err(io_at(parent))?;
    }
    Ok(())
}

struct TrialLog {
    file: File,
    unsynced: usize,
}

/// The checkpoints of a run: one journal file per trial, and
/// `generations.csv` growing row by row.
pub struct FileJournal {
    dir: PathBuf,
    every: usize,
    finished: BTreeMap<(String, usize), Vec<FinishedGeneration>>,
    logs: Mutex<BTreeMap<(String, usize), TrialLog>>,
    /// `generations.csv`, opened at the first finished generation (so that
    /// a run that finishes none leaves none).
    csv: Mutex<Option<File>>,
    csv_path: PathBuf,
}

/// The file in `checkpoints/` that says which slice of its run a folder runs.
const SLICE_FILE: &str = "slice";

fn journal_name(setting: Setting, trial: usize) -> String {
    format!("{setting}_trial{trial:02}.log")
}

/// The (setting, trial) of a journal's file name, `SETTING_trialNN.log`.
fn parse_journal_name(path: &Path) -> Option<(Setting, usize)> {
    let name = path.file_name()?.to_str()?.strip_suffix(".log")?;
    let (setting, trial) = name.split_once("_trial")?;
    Some((setting.parse().ok()?, trial.parse().ok()?))
}

/// One trial's checkpoint in a run folder.
#[derive(Clone, Debug)]
pub struct TrialCheckpoint {
    pub setting: Setting,
    pub trial: usize,
    pub path: PathBuf,
    /// The complete generations it holds.
    pub generations: usize,
}

/// The trials' checkpoints of the run folder `dir`, read without changing them.
pub fn trial_checkpoints(dir: &Path) -> Result<Vec<TrialCheckpoint>, FolderError> {
    let checkpoints = dir.join("checkpoints");
    let mut all = Vec::new();
    for entry in std::fs::read_dir(&checkpoints).map_err(io_at(&checkpoints))? {
        let path = entry.map_err(io_at(&checkpoints))?.path();
        let Some((setting, trial)) = parse_journal_name(&path) else { continue };
        let text = std::fs::read(&path).map_err(io_at(&path))?;
        let generations = read_journal(&text, setting, trial).0.len();
        all.push(TrialCheckpoint { setting, trial, path, generations });
    }
    all.sort_by(|a, b| a.path.cmp(&b.path));
    Ok(all)
}

/// One journal line: the CSV row, a tab, the fitness values.
fn journal_line(record: &GenerationRecord, fitness: &[f64]) -> String {
    let fitness: Vec<String> = fitness.iter().map(f64::to_string).collect();
    format!("{}\t{}\n", record.csv_line(), fitness.join(" "))
}

fn parse_journal_line(line: &str) -> Option<FinishedGeneration> {
    let (row, fitness) = line.split_once('\t')?;
    let record = GenerationRecord::from_csv_line(row).ok()?;
    let fitness = fitness.split(' ').map(|f| f.parse::<f64>().ok()).collect::<Option<Vec<f64>>>()?;
    Some(FinishedGeneration { record, fitness })
}

impl FileJournal {
    fn open(dir: &Path, every: usize) -> Result<FileJournal, FolderError> {
        let checkpoints = dir.join("checkpoints");
        let mut finished = BTreeMap::new();
        let mut logs = BTreeMap::new();
        for entry in std::fs::read_dir(&checkpoints).map_err(io_at(&checkpoints))? {
            let path = entry.map_err(io_at(&checkpoints))?.path();
            let Some((setting, trial)) = parse_journal_name(&path) else { continue };
            let text = std::fs::read(&path).map_err(io_at(&path))?;
            let (done, valid_len) = read_journal(&text, setting, trial);
            let file = OpenOptions::new().write(true).open(&path).map_err(io_at(&path))?;
            // Drop a line cut short (and anything after it), so that appends continue cleanly.
            file.set_len(valid_len as u64).map_err(io_at(&path))?;
            let mut file = file;
            file.seek(io::SeekFrom::End(0)).map_err(io_at(&path))?;
            finished.insert((setting.to_string(), trial), done);
            logs.insert((setting.to_string(), trial), TrialLog { file, unsynced: 0 });
        }
        let csv_path = dir.join("generations.csv");
        Ok(FileJournal { dir: checkpoints, every, finished, logs: Mutex::new(logs), csv: Mutex::new(None), csv_path })
    }

    /// Generations the checkpoints hold, over all trials.
    pub fn finished_generations(&self) -> usize {
        self.finished.values().map(Vec::len).sum()
    }

    /// Syncs every journal to disk (at the end of a run, or when stopped).
    pub fn sync(&self) -> io::Result<()> {
        let mut logs = self.logs.lock().unwrap_or_else(|e| e.into_inner());
        for log in logs.values_mut() {
            log.file.sync_data()?;
            log.unsynced = 0;
        }
        match self.csv.lock().unwrap_or_else(|e| e.into_inner()).as_ref() {
            Some(csv) => csv.sync_data(),
            None => Ok(()),
        }
    }

    fn append_row(&self, record: &GenerationRecord) -> io::Result<()> {
        let mut csv = self.csv.lock().unwrap_or_else(|e| e.into_inner());
        if csv.is_none() {
            let fresh = !self.csv_path.exists();
            let mut f = OpenOptions::new().create(true).append(true).open(&self.csv_path)?;
            if fresh {
                writeln!(f, "{}", kilobot_evolve::results::CSV_HEADER)?;
            }
            *csv = Some(f);
        }
        writeln!(csv.as_mut().expect("opened above"), "{}", record.csv_line())
    }
}

/// The complete, consecutive generations of a journal's text, and the
/// length of the text they take.
fn read_journal(text: &[u8], setting: Setting, trial: usize) -> (Vec<FinishedGeneration>, usize) {
    let mut done = Vec::new();
    let mut valid = 0;
    for line in text.split_inclusive(|&b| b == b'\n') {
        let Some(line) = line.strip_suffix(b"\n").and_then(|l| std::str::from_utf8(l).ok()) else { break };
        match parse_journal_line(line) {
            Some(g) if g.record.generation == done.len() && g.record.setting == setting && g.record.trial == trial => {
                valid += line.len() + 1;
                done.push(g);
            }
            _ => break,
        }
    }
    (done, valid)
}

fn journal_error(e: impl std::error::Error + Send + Sync + 'static) -> EvolveError {
    EvolveError::Journal(Box::new(e))
}

impl Journal for FileJournal {
    fn finished(&self, setting: Setting, trial: usize) -> Result<Vec<FinishedGeneration>, EvolveError> {
        Ok(self.finished.get(&(setting.to_string(), trial)).cloned().unwrap_or_default())
    }

    fn generation_finished(&self, record: &GenerationRecord, fitness: &[f64]) -> Result<(), EvolveError> {
        let key = (record.setting.to_string(), record.trial);
        let mut logs = self.logs.lock().unwrap_or_else(|e| e.into_inner());
        if !logs.contains_key(&key) {
            let path = self.dir.join(journal_name(record.setting, record.trial));
            let file = OpenOptions::new().create(true).append(true).open(&path).map_err(journal_error)?;
            logs.insert(key.clone(), TrialLog { file, unsynced: 0 });
        }
        let log = logs.get_mut(&key).expect("inserted above");
        log.file.write_all(journal_line(record, fitness).as_bytes()).map_err(journal_error)?;
        log.unsynced += 1;
        if log.unsynced >= self.every {
            log.file.sync_data().map_err(journal_error)?;
            log.unsynced = 0;
        }
        drop(logs);
        self.append_row(record).map_err(journal_error)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use kilobot_evolve::results::MeanMetrics;

    fn record(generation: usize) -> GenerationRecord {
        GenerationRecord {
            setting: "NM".parse().unwrap(),
            trial: 2,
            generation,
            group_performance: 10.0 + generation as f64,
            best_fitness: 1.0 / 3.0,
            mean_fitness: 0.2,
            mean_left: 0.5,
            mean_right: 0.25,
            metrics: MeanMetrics::default(),
        }
    }

    #[test]
    fn a_journal_reads_back_up_to_its_first_torn_line() {
        let setting: Setting = "NM".parse().unwrap();
        let mut text = String::new();
        for g in 0..3 {
            text.push_str(&journal_line(&record(g), &[0.1, f64::NEG_INFINITY, 2.0 / 3.0]));
        }
        let whole = text.len();
        text.push_str(&journal_line(&record(3), &[0.5])[..10]);
        let (done, valid) = read_journal(text.as_bytes(), setting, 2);
        assert_eq!(done.len(), 3);
        assert_eq!(valid, whole);
        assert_eq!(done[2].record.csv_line(), record(2).csv_line());
        assert_eq!(done[1].fitness[2].to_bits(), (2.0f64 / 3.0).to_bits());
        // A gap or another trial's line ends what counts.
        let skipped = journal_line(&record(0), &[1.0]) + &journal_line(&record(2), &[1.0]);
        assert_eq!(read_journal(skipped.as_bytes(), setting, 2).0.len(), 1);
        assert_eq!(read_journal(text.as_bytes(), setting, 3).0.len(), 0);
    }
}
