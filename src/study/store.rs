//! Studies that survive interruption and spread over machines.
//!
//! A study's output folder holds `study.json` (the study, which shard of it, and a fingerprint) and
//! `chunks/`, one self-contained file per finished *work unit*: one variant on a contiguous range of
//! seeds, with its per-run rows (about 80 bytes a run), the [`CurveSummary`] of its learning curves
//! (exact histograms, whose size does not grow with the runs) and a serialised hdrhistogram of its
//! wall-clock times. Every file is written atomically, so after any interruption (Ctrl-C or SIGKILL) the folder
//! holds only whole chunks, and `--resume` computes exactly the missing ones. Runs depend only on
//! their seed, so a resumed, sharded or merged study equals an uninterrupted one in every column but
//! the wall-clock ones.
//!
//! `--shard I/N` runs the I-th of N contiguous slices of every variant's seeds; [`merge`] checks
//! that a set of shard folders belongs to one study and covers every seed exactly once.
//!
//! **Finished variants.** With `--condense`, in a whole (unsharded) study, a variant whose chunks
//! are all present is also written to `variants/vNNNNN.json`: its rows, evaluations and exact
//! rows, and its curves [condensed](super::curves::Condensed) to what the reports read. Such a file
//! stands for all the variant's chunks: `--resume` skips the variant and [`merge`] reads it instead
//! of them, to the same results bit for bit. Chunks are large where window means rarely repeat (136 MB a variant on
//! CliffWalkingSlippery) and are not committed; the finished variants are, so a study longer than
//! one machine's session goes on elsewhere from what was committed (docs/guide/studies.md).
//! Shards keep only chunks, which merge across shards; condensed curves do not.
//!
//! **Integrity.** Every chunk and the manifest are written as `{"sha256": "<hex>", "body": {..}}`,
//! the SHA-256 of the body's exact bytes (RustCrypto's `sha2`: the standard digest, pure Rust, no
//! build script; the files are small, so speed does not matter). A chunk that fails its check, does
//! not parse, or does not hold the unit its name says is reported by name: `--resume` recomputes it
//! (runs are deterministic) and `merge` refuses the folder. Results are only ever built from
//! chunks that pass.

use super::curves::{Condensed, CurveSummary};
use super::{Study, VariantRuns};
use crate::engine::parallel::{Plan, RunSummary};
use crate::error::Error;
use crate::fsio::write_atomic;
use crate::learn::deep::eval::EvalResult;
use base64::Engine as _;
use hdrhistogram::serialization::Serializer as _;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

/// Seeds per work unit (a chunk file) of studies of up to `32 * DEFAULT_CHUNK` seeds.
pub const DEFAULT_CHUNK: u64 = 1000;

/// The chunk size `--chunk` defaults to: [`DEFAULT_CHUNK`], or for larger studies at most 32 chunks
/// a variant (in whole thousands of seeds). A chunk's curve summary has a bounded size, so a
/// variant's files then stay bounded too, but for its per-run rows.
pub fn default_chunk(seeds: u64) -> u64 {
    DEFAULT_CHUNK.max(seeds.div_ceil(32).div_ceil(DEFAULT_CHUNK) * DEFAULT_CHUNK)
}

/// The version of `study.json` and of the chunks this ftql writes and reads: 3 since the chunks
/// hold curve summaries instead of every run's curve.
pub const FORMAT: u32 = 3;

/// Which slice of the seeds a folder holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub index: u64,
    pub count: u64,
}

impl Shard {
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    /// The seeds (offsets from the base seed) of this shard: the I-th of N contiguous slices.
    pub fn range(&self, seeds: u64) -> (u64, u64) {
        let lo = seeds * self.index / self.count;
        let hi = seeds * (self.index + 1) / self.count;
        (lo, hi)
    }
}

impl std::str::FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = || format!("invalid shard '{s}': write I/N with 0 <= I < N, e.g. 2/8");
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let (index, count): (u64, u64) = (
            i.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if count == 0 || index >= count || count > 100_000 {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

/// `study.json`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Manifest {
    pub format: u32,
    /// The study definition, as JSON; two folders belong to one study when these are equal.
    pub study: serde_json::Value,
    pub shard: Shard,
    pub chunk: u64,
    pub ftql_version: String,
}

impl Manifest {
    pub fn new(study: &Study, shard: Shard, chunk: u64) -> Manifest {
        Manifest {
            format: FORMAT,
            study: serde_json::to_value(study).expect("a study serialises"),
            shard,
            chunk,
            ftql_version: env!("CARGO_PKG_VERSION").into(),
        }
    }
}

/// One finished work unit.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Chunk {
    pub variant: usize,
    /// Seed offsets `lo..hi` from the base seed.
    pub lo: u64,
    pub hi: u64,
    #[serde(with = "rows")]
    pub runs: Vec<RunSummary>,
    pub curves: CurveSummary,
    /// Greedy evaluations of deep runs (absent in tabular chunks, and in chunks written before
    /// deep learners existed).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub evals: Vec<Option<EvalResult>>,
    /// The runs against Q* on the toy-text tasks (docs#exact-values; absent elsewhere).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub exact: Vec<Option<crate::learn::tabular::exact::ExactRow>>,
    /// hdrhistogram (V2 serialisation, base64) of the runs' wall-clock ns to first success.
    pub wall_hdr: String,
}

/// A finished variant of a whole study: everything its chunks hold, with the curves condensed.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Finished {
    pub variant: usize,
    /// The study's seeds, all of which it holds, in seed order.
    pub seeds: u64,
    #[serde(with = "rows")]
    pub runs: Vec<RunSummary>,
    pub curves: Condensed,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub evals: Vec<Option<EvalResult>>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub exact: Vec<Option<crate::learn::tabular::exact::ExactRow>>,
    /// As a chunk's, of all the variant's runs.
    pub wall_hdr: String,
}

/// A chunk's runs as arrays in [`RunSummary`]'s field order, about 80 bytes a run where objects
/// take 260. Reading needs no code: serde's derived `Deserialize` of a struct reads a sequence of
/// its fields as well as a map.
mod rows {
    use super::RunSummary;
    use crate::engine::parallel::opt_display;
    use serde::ser::{SerializeTuple, Serializer};
    use serde::{Deserialize, Deserializer, Serialize};
    use std::fmt::Display;

    /// A field `RunSummary` writes `with = "opt_display"`, written the same way in a row.
    struct Shown<'a, T>(&'a Option<T>);

    impl<T: Display> Serialize for Shown<'_, T> {
        fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
            opt_display::serialize(self.0, s)
        }
    }

    struct Row<'a>(&'a RunSummary);

    impl Serialize for Row<'_> {
        fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
            let r = self.0;
            let mut t = s.serialize_tuple(13)?;
            t.serialize_element(&r.seed)?;
            t.serialize_element(&r.first_success_episode)?;
            t.serialize_element(&Shown(&r.a))?;
            t.serialize_element(&Shown(&r.b))?;
            t.serialize_element(&Shown(&r.c))?;
            t.serialize_element(&r.steps_to_first_success)?;
            t.serialize_element(&r.wall_ns_to_first_success)?;
            t.serialize_element(&r.total_steps)?;
            t.serialize_element(&r.ft_corrections)?;
            t.serialize_element(&r.change_at)?;
            t.serialize_element(&r.re_success)?;
            t.serialize_element(&Shown(&r.after_change))?;
            t.serialize_element(&r.group_lanes)?;
            t.end()
        }
    }

    pub fn serialize<S: Serializer>(runs: &[RunSummary], s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(runs.iter().map(Row))
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<RunSummary>, D::Error> {
        Vec::deserialize(d)
    }
}

fn chunk_path(dir: &Path, variant: usize, lo: u64, hi: u64) -> PathBuf {
    dir.join("chunks")
        .join(format!("v{variant:05}-{lo:09}-{hi:09}.json"))
}

fn finished_path(dir: &Path, variant: usize) -> PathBuf {
    dir.join("variants").join(format!("v{variant:05}.json"))
}

/// Whether `dir` holds variant `v` finished (in a whole study only; checked when read).
fn is_finished(dir: &Path, shard: Shard, v: usize) -> bool {
    shard == Shard::WHOLE && finished_path(dir, v).exists()
}

/// Whether unit `(v, lo, hi)` needs no computing: its chunk, or its whole variant, is on disk.
fn unit_done(dir: &Path, shard: Shard, (v, lo, hi): (usize, u64, u64)) -> bool {
    is_finished(dir, shard, v) || chunk_path(dir, v, lo, hi).exists()
}

/// Finished variant `v` of `study` in `dir`, checked: its checksum, and that it holds that
/// variant's every seed.
pub fn read_finished(dir: &Path, study: &Study, v: usize) -> Result<Finished, FileProblem> {
    let f: Finished = read_checked(&finished_path(dir, v))?;
    let n = study.seeds;
    let exact_ok = f.exact.is_empty() || f.exact.len() as u64 == n;
    let evals_ok = f.evals.is_empty() || f.evals.len() as u64 == n;
    if f.variant != v
        || f.seeds != n
        || f.runs.len() as u64 != n
        || f.curves.runs != n
        || !exact_ok
        || !evals_ok
    {
        return Err(FileProblem::Mismatch(format!(
            "variant {} of {} seeds with {} runs and curves of {}, expected variant {v} of {n} seeds",
            f.variant,
            f.seeds,
            f.runs.len(),
            f.curves.runs
        )));
    }
    Ok(f)
}

/// Write every variant of a whole study whose chunks are all in `dir` and which is not yet
/// finished there to `variants/` (see the module's doc).
pub fn finish_variants(dir: &Path, study: &Study, shard: Shard, chunk: u64) -> Result<(), Error> {
    (0..study.variants.len()).try_for_each(|v| finish_variant(dir, study, shard, chunk, v))
}

/// [`finish_variants`] of variant `v` alone.
fn finish_variant(
    dir: &Path,
    study: &Study,
    shard: Shard,
    chunk: u64,
    v: usize,
) -> Result<(), Error> {
    let all_chunks = || {
        units(study, shard, chunk)
            .into_iter()
            .filter(|u| u.0 == v)
            .all(|(v, lo, hi)| chunk_path(dir, v, lo, hi).exists())
    };
    if shard != Shard::WHOLE || is_finished(dir, shard, v) || !all_chunks() {
        return Ok(());
    }
    let mut r = VariantRuns::empty(&study.variants[v].cfg);
    add_chunks(&mut r, dir, study, shard, chunk, v)?;
    let f = Finished {
        variant: v,
        seeds: study.seeds,
        wall_hdr: hdr_base64(r.runs.iter().filter_map(|r| r.wall_ns_to_first_success)),
        curves: r.curves.condense(),
        runs: r.runs,
        evals: r.evals,
        exact: r.exact,
    };
    let path = finished_path(dir, v);
    crate::fsio::prepare_dir(path.parent().expect("in variants/"))?;
    write_atomic(&path, &checked_bytes(&f))
}

fn units(study: &Study, shard: Shard, chunk: u64) -> Vec<(usize, u64, u64)> {
    let (lo, hi) = shard.range(study.seeds);
    let mut u = Vec::new();
    for v in 0..study.variants.len() {
        let mut a = lo;
        while a < hi {
            let b = (a + chunk).min(hi);
            u.push((v, a, b));
            a = b;
        }
    }
    u
}

fn hdr_base64(ns: impl Iterator<Item = u64>) -> String {
    let mut h =
        hdrhistogram::Histogram::<u64>::new_with_bounds(1, 1 << 50, 3).expect("valid bounds");
    for v in ns {
        h.saturating_record(v.max(1));
    }
    let mut buf = Vec::new();
    hdrhistogram::serialization::V2Serializer::new()
        .serialize(&h, &mut buf)
        .expect("serialising to memory cannot fail");
    base64::engine::general_purpose::STANDARD.encode(buf)
}

/// What a checked file holds on disk.
#[derive(Serialize, Deserialize)]
struct Checked<'a> {
    sha256: String,
    #[serde(borrow)]
    body: &'a serde_json::value::RawValue,
}

fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::Digest;
    sha2::Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// `value` as a checked file's bytes.
fn checked_bytes<T: Serialize>(value: &T) -> Vec<u8> {
    let body = serde_json::to_string(value).expect("study files serialise");
    let raw = serde_json::value::RawValue::from_string(body).expect("valid JSON");
    serde_json::to_vec(&Checked {
        sha256: sha256_hex(raw.get().as_bytes()),
        body: &raw,
    })
    .expect("serialises")
}

/// Why a checked file cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum FileProblem {
    #[error("cannot be read: {0}")]
    Unreadable(std::io::Error),
    #[error("is not an ftql checked file (written by an older ftql, or damaged): {0}")]
    NotChecked(serde_json::Error),
    #[error(
        "fails its checksum (sha256 {found} != recorded {recorded}): it was changed after it was written"
    )]
    Checksum { recorded: String, found: String },
    #[error("passes its checksum but does not parse: {0}")]
    Parse(serde_json::Error),
    #[error("holds another unit than its name says ({0})")]
    Mismatch(String),
}

/// Read a checked file: the checksum first, then the body.
fn read_checked<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<T, FileProblem> {
    from_checked_bytes(&std::fs::read(path).map_err(FileProblem::Unreadable)?)
}

/// A checked file's contents: the checksum first, then the body (public for the fuzz targets).
pub fn from_checked_bytes<T: for<'de> Deserialize<'de>>(text: &[u8]) -> Result<T, FileProblem> {
    let c: Checked = serde_json::from_slice(text).map_err(FileProblem::NotChecked)?;
    let found = sha256_hex(c.body.get().as_bytes());
    if found != c.sha256 {
        return Err(FileProblem::Checksum {
            recorded: c.sha256,
            found,
        });
    }
    serde_json::from_str(c.body.get()).map_err(FileProblem::Parse)
}

fn read_json<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<T, Error> {
    read_checked(path).map_err(|e| Error::Input(format!("{}: {e}", path.display())))
}

/// The chunk of unit `(v, lo, hi)` in `dir`, checked: its checksum, and that it holds that unit.
pub fn read_chunk(dir: &Path, v: usize, lo: u64, hi: u64) -> Result<Chunk, FileProblem> {
    let c: Chunk = read_checked(&chunk_path(dir, v, lo, hi))?;
    if c.variant != v
        || c.lo != lo
        || c.hi != hi
        || c.runs.len() as u64 != hi - lo
        || c.curves.runs() != hi - lo
    {
        return Err(FileProblem::Mismatch(format!(
            "variant {} seeds {}..{} with {} runs and curves of {}, expected variant {v} seeds {lo}..{hi}",
            c.variant,
            c.lo,
            c.hi,
            c.runs.len(),
            c.curves.runs()
        )));
    }
    Ok(c)
}

/// How a run ended.
#[derive(Debug, PartialEq, Eq)]
pub enum Outcome {
    /// Every unit of the shard is in the folder.
    Complete,
    /// Stopped by the interrupt flag; `done` of `total` units are in the folder.
    Interrupted { done: usize, total: usize },
}

/// The one writer of a study folder: an exclusive OS lock (`flock` on Linux, through
/// `std::fs::File::try_lock`, stable since Rust 1.89; no crate is needed) on `DIR/.lock`, which also
/// holds the writer's pid. The kernel drops the lock when the process ends however it ends, so a
/// killed writer leaves no stale lock. Readers (`merge`) never take it.
#[derive(Debug)]
pub struct FolderLock {
    _file: std::fs::File,
}

/// Take `dir`'s writer lock, or say which process holds it.
pub fn lock(dir: &Path) -> Result<FolderLock, Error> {
    use std::io::{Read, Seek, Write};
    crate::fsio::prepare_dir(dir)?;
    let path = dir.join(".lock");
    let werr = |source| Error::Write {
        path: path.display().to_string(),
        source,
    };
    let mut f = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .open(&path)
        .map_err(werr)?;
    match f.try_lock() {
        Ok(()) => {}
        Err(std::fs::TryLockError::WouldBlock) => {
            let mut holder = String::new();
            let _ = f.read_to_string(&mut holder);
            return Err(Error::Input(format!(
                "{} is being written by another ftql (pid {}): one writer per folder; wait for it, \
                 stop it, or choose another --out",
                dir.display(),
                holder.trim()
            )));
        }
        Err(std::fs::TryLockError::Error(e)) => return Err(werr(e)),
    }
    f.set_len(0).map_err(werr)?;
    f.rewind().map_err(werr)?;
    write!(f, "{}", std::process::id()).map_err(werr)?;
    f.flush().map_err(werr)?;
    Ok(FolderLock { _file: f })
}

/// Open (or create) a study folder for `study`/`shard` and become its one writer (the lock is held
/// while the returned guard lives). A folder that already holds a study is refused unless
/// `resume`; with `resume`, its study must be this one.
pub fn open(
    dir: &Path,
    study: &Study,
    shard: Shard,
    chunk: u64,
    resume: bool,
) -> Result<FolderLock, Error> {
    let guard = lock(dir)?;
    let m = Manifest::new(study, shard, chunk);
    let path = dir.join("study.json");
    if path.exists() {
        if !resume {
            return Err(Error::Input(format!(
                "{} already holds a study: add --resume to finish it, or choose another --out",
                dir.display()
            )));
        }
        let old: Manifest = read_json(&path)?;
        older_format(dir, &old)?;
        if old.study != m.study || old.shard != m.shard || old.chunk != m.chunk {
            return Err(Error::Input(format!(
                "{} holds a different study (or shard, or chunk size) than the one asked for: refusing to resume; \
                 rerun with the original command, or choose another --out",
                dir.display()
            )));
        }
        // A folder carried to another machine holds its manifest (and its finished variants)
        // but not the chunks, which are never committed.
        crate::fsio::prepare_dir(&dir.join("chunks"))?;
        return Ok(guard);
    }
    if resume {
        return Err(Error::Input(format!(
            "--resume: {} holds no study to resume",
            path.display()
        )));
    }
    crate::fsio::prepare_dir(&dir.join("chunks"))?;
    write_atomic(&path, &checked_bytes(&m))?;
    Ok(guard)
}

/// Refuse a folder written in another format than this ftql's [`FORMAT`], saying what to do.
fn older_format(dir: &Path, m: &Manifest) -> Result<(), Error> {
    if m.format == FORMAT {
        return Ok(());
    }
    Err(Error::Input(format!(
        "{} holds a study in format {} and this ftql reads format {FORMAT} (since format 3 the \
         chunks hold curve summaries instead of every run's curve): finish or merge it with the ftql \
         that wrote it, or run the study again into a new --out",
        dir.display(),
        m.format
    )))
}

/// Run every missing unit of the folder's shard. `stop` is polled between units. With `condense`,
/// each variant is written finished as soon as its last chunk is ([`finish_variants`]), and so is
/// any variant whose chunks were all there already.
#[allow(clippy::too_many_arguments)]
pub fn run_units(
    dir: &Path,
    study: &Study,
    shard: Shard,
    chunk: u64,
    condense: bool,
    plan: &Plan,
    stop: &AtomicBool,
    progress: &(dyn Fn(usize, u64) + Sync),
) -> Result<Outcome, Error> {
    if condense {
        finish_variants(dir, study, shard, chunk)?;
    }
    let all = units(study, shard, chunk);
    let todo: Vec<_> = all
        .iter()
        .copied()
        .filter(|&u| !unit_done(dir, shard, u))
        .collect();
    let already = all.len() - todo.len();
    for (done, (v, lo, hi)) in (already..).zip(todo) {
        if stop.load(Ordering::SeqCst) {
            return Ok(Outcome::Interrupted {
                done,
                total: all.len(),
            });
        }
        let seeds: Vec<u64> = (study.base_seed + lo..study.base_seed + hi).collect();
        let r = super::run_variant(&study.variants[v].cfg, &seeds, plan, progress)?;
        let wall_hdr = hdr_base64(r.runs.iter().filter_map(|r| r.wall_ns_to_first_success));
        let c = Chunk {
            variant: v,
            lo,
            hi,
            runs: r.runs,
            curves: r.curves,
            evals: r.evals,
            exact: r.exact,
            wall_hdr,
        };
        // Mid-run, a failed write (disk full, file size limit, permissions) is the machine's
        // fault: stop with exit code 1, the finished chunks kept, `--resume` to finish.
        write_atomic(&chunk_path(dir, v, lo, hi), &checked_bytes(&c)).map_err(|e| match e {
            Error::Write { path, source } => Error::WriteFailed {
                path: format!(
                    "{path} ({done} of {} chunks are saved; free the space or lift the limit, then rerun with --resume)",
                    all.len()
                ),
                source,
            },
            e => e,
        })?;
        // Only this unit's variant can have just become whole.
        if condense {
            finish_variant(dir, study, shard, chunk, v)?;
        }
    }
    Ok(Outcome::Complete)
}

/// The finished variants and chunk files of a shard that are present but cannot be used (failed
/// checksum, unparsable, or holding another unit), with why. `--resume` reports and recomputes them.
pub fn damaged_chunks(
    dir: &Path,
    study: &Study,
    shard: Shard,
    chunk: u64,
) -> Vec<(PathBuf, FileProblem)> {
    let finished = (0..study.variants.len())
        .filter(|&v| is_finished(dir, shard, v))
        .filter_map(|v| {
            read_finished(dir, study, v)
                .err()
                .map(|e| (finished_path(dir, v), e))
        });
    let chunks = units(study, shard, chunk)
        .into_iter()
        .filter(|&(v, lo, hi)| chunk_path(dir, v, lo, hi).exists())
        .filter_map(|(v, lo, hi)| {
            read_chunk(dir, v, lo, hi)
                .err()
                .map(|e| (chunk_path(dir, v, lo, hi), e))
        });
    finished.chain(chunks).collect()
}

/// Units of a shard that are present.
pub fn count_done(dir: &Path, study: &Study, shard: Shard, chunk: u64) -> (usize, usize) {
    let all = units(study, shard, chunk);
    let done = all.iter().filter(|&&u| unit_done(dir, shard, u)).count();
    (done, all.len())
}

/// Load the study's runs from folders whose shards together cover every seed exactly once.
/// `dirs` with their manifests; refuses missing, duplicated or foreign shards, naming them.
pub fn merge(study: &Study, dirs: &[(PathBuf, Manifest)]) -> Result<Vec<VariantRuns>, Error> {
    let reference = Manifest::new(study, Shard::WHOLE, 0).study;
    let mut count = None;
    let mut seen: Vec<Option<&PathBuf>> = Vec::new();
    for (d, m) in dirs {
        older_format(d, m)?;
        if m.study != reference {
            return Err(Error::Input(format!(
                "{} holds a shard of another study",
                d.display()
            )));
        }
        let n = *count.get_or_insert(m.shard.count);
        if m.shard.count != n {
            return Err(Error::Input(format!(
                "{} is shard {}/{} but the others are shards of {n}",
                d.display(),
                m.shard.index,
                m.shard.count
            )));
        }
        if seen.is_empty() {
            seen = vec![None; n as usize];
        }
        if let Some(prev) = seen[m.shard.index as usize] {
            return Err(Error::Input(format!(
                "shard {}/{n} is given twice: {} and {}",
                m.shard.index,
                prev.display(),
                d.display()
            )));
        }
        seen[m.shard.index as usize] = Some(d);
    }
    let missing: Vec<String> = seen
        .iter()
        .enumerate()
        .filter(|(_, s)| s.is_none())
        .map(|(i, _)| format!("{i}/{}", seen.len()))
        .collect();
    if !missing.is_empty() {
        return Err(Error::Input(format!(
            "missing shards: {}",
            missing.join(", ")
        )));
    }
    let mut out: Vec<VariantRuns> = study
        .variants
        .iter()
        .map(|v| {
            let mut r = VariantRuns::empty(&v.cfg);
            r.runs.reserve_exact(study.seeds as usize);
            r
        })
        .collect();
    // Shards in index order, units in seed order: the runs come out in seed order.
    let mut ordered: Vec<&(PathBuf, Manifest)> = dirs.iter().collect();
    ordered.sort_by_key(|(_, m)| m.shard.index);
    for (d, m) in &ordered {
        let (done, total) = count_done(d, study, m.shard, m.chunk);
        if done != total {
            return Err(Error::Input(format!(
                "{} is incomplete ({done} of {total} chunks): finish it with --resume first",
                d.display()
            )));
        }
    }
    for (v, variant_out) in out.iter_mut().enumerate() {
        for (d, m) in &ordered {
            if is_finished(d, m.shard, v) {
                let f = read_finished(d, study, v).map_err(|e| {
                    Error::Input(format!(
                        "{}: {e}; refusing to merge (delete it and rerun with --resume to recompute it)",
                        finished_path(d, v).display()
                    ))
                })?;
                variant_out.curves = CurveSummary::from_condensed(f.curves)
                    .map_err(|e| Error::Input(format!("{}: {e}", finished_path(d, v).display())))?;
                add_rows(variant_out, f.runs, f.evals, f.exact);
            } else {
                add_chunks(variant_out, d, study, m.shard, m.chunk, v)?;
            }
        }
    }
    Ok(out)
}

/// Add the chunks of variant `v` in shard folder `d` to `variant_out`, in seed order.
fn add_chunks(
    variant_out: &mut VariantRuns,
    d: &Path,
    study: &Study,
    shard: Shard,
    chunk: u64,
    v: usize,
) -> Result<(), Error> {
    for (uv, lo, hi) in units(study, shard, chunk) {
        if uv != v {
            continue;
        }
        let c = read_chunk(d, v, lo, hi).map_err(|e| {
            Error::Input(format!(
                "{}: {e}; refusing to merge (rerun that shard with --resume to recompute it)",
                chunk_path(d, v, lo, hi).display()
            ))
        })?;
        if study.variants[v].cfg.has_evals() && c.evals.len() != c.runs.len() {
            return Err(Error::Input(format!(
                "{}: chunk {v}/{lo}-{hi} of an evaluated variant has no evaluations",
                d.display()
            )));
        }
        variant_out.curves.merge(&c.curves).map_err(|e| {
            Error::Input(format!(
                "{}: {e}; refusing to merge",
                chunk_path(d, v, lo, hi).display()
            ))
        })?;
        add_rows(variant_out, c.runs, c.evals, c.exact);
    }
    Ok(())
}

/// Append a unit's rows; the rows on disk leave out `first_optimal_episode`, which their exact
/// rows hold.
fn add_rows(
    out: &mut VariantRuns,
    mut runs: Vec<RunSummary>,
    evals: Vec<Option<EvalResult>>,
    exact: Vec<Option<crate::learn::tabular::exact::ExactRow>>,
) {
    for (r, e) in runs.iter_mut().zip(&exact) {
        r.first_optimal_episode = e.and_then(|e| e.result.first_optimal_episode);
    }
    out.runs.extend(runs);
    out.evals.extend(evals);
    out.exact.extend(exact);
}

/// Read a folder's manifest.
pub fn manifest(dir: &Path) -> Result<Manifest, Error> {
    let p = dir.join("study.json");
    if !p.exists() {
        return Err(Error::Input(format!(
            "{} is not a study folder (no study.json)",
            dir.display()
        )));
    }
    read_json(&p)
}

/// The study a manifest describes.
pub fn study_of(m: &Manifest) -> Result<Study, Error> {
    serde_json::from_value(m.study.clone()).map_err(|e| Error::Input(format!("study.json: {e}")))
}
