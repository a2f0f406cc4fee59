//! Studies that survive interruption and spread over machines.
//!
//! A study's output folder holds `study.json` (the study, which shard of it, and a fingerprint) and
//! `chunks/`, one self-contained file per finished *work unit*: one variant on a contiguous range of
//! seeds, with its per-run rows, learning curves and a serialised hdrhistogram of its wall-clock
//! times. Every file is written atomically, so after any interruption (Ctrl-C or SIGKILL) the folder
//! holds only whole chunks, and `--resume` computes exactly the missing ones. Runs depend only on
//! their seed, so a resumed, sharded or merged study equals an uninterrupted one in every column but
//! the wall-clock ones.
//!
//! `--shard I/N` runs the I-th of N contiguous slices of every variant's seeds; [`merge`] checks
//! that a set of shard folders belongs to one study and covers every seed exactly once.

use super::{Study, VariantRuns};
use crate::engine::parallel::{Plan, RunSummary};
use crate::error::Error;
use crate::learn::deep::eval::EvalResult;
use crate::report::atomic;
use base64::Engine as _;
use hdrhistogram::serialization::Serializer as _;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

/// Seeds per work unit (a chunk file).
pub const DEFAULT_CHUNK: u64 = 1000;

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
            format: 1,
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
    pub runs: Vec<RunSummary>,
    pub curves: Vec<Vec<f32>>,
    /// Greedy evaluations of deep runs (absent in tabular chunks, and in chunks written before
    /// deep learners existed).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub evals: Vec<Option<EvalResult>>,
    /// hdrhistogram (V2 serialisation, base64) of the runs' wall-clock ns to first success.
    pub wall_hdr: String,
}

fn chunk_path(dir: &Path, variant: usize, lo: u64, hi: u64) -> PathBuf {
    dir.join("chunks")
        .join(format!("v{variant:05}-{lo:09}-{hi:09}.json"))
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

fn read_json<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<T, Error> {
    let text = std::fs::read(path).map_err(|source| Error::Read {
        path: path.display().to_string(),
        source,
    })?;
    serde_json::from_slice(&text)
        .map_err(|e| Error::Input(format!("{}: not a valid ftql file: {e}", path.display())))
}

/// How a run ended.
#[derive(Debug, PartialEq, Eq)]
pub enum Outcome {
    /// Every unit of the shard is in the folder.
    Complete,
    /// Stopped by the interrupt flag; `done` of `total` units are in the folder.
    Interrupted { done: usize, total: usize },
}

/// Open (or create) a study folder for `study`/`shard`. A folder that already holds a study is
/// refused unless `resume`; with `resume`, its study must be this one.
pub fn open(
    dir: &Path,
    study: &Study,
    shard: Shard,
    chunk: u64,
    resume: bool,
) -> Result<(), Error> {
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
        if old.study != m.study || old.shard != m.shard || old.chunk != m.chunk {
            return Err(Error::Input(format!(
                "{} holds a different study (or shard, or chunk size) than the one asked for: refusing to resume; \
                 rerun with the original command, or choose another --out",
                dir.display()
            )));
        }
        return Ok(());
    }
    if resume {
        return Err(Error::Input(format!(
            "--resume: {} holds no study to resume",
            path.display()
        )));
    }
    crate::report::prepare_dir(&dir.join("chunks"))?;
    atomic::write(
        &path,
        &serde_json::to_vec_pretty(&m).expect("manifest serialises"),
    )
}

/// Run every missing unit of the folder's shard. `stop` is polled between units.
pub fn run_units(
    dir: &Path,
    study: &Study,
    shard: Shard,
    chunk: u64,
    plan: &Plan,
    stop: &AtomicBool,
    progress: &(dyn Fn(usize, u64) + Sync),
) -> Result<Outcome, Error> {
    let all = units(study, shard, chunk);
    let todo: Vec<_> = all
        .iter()
        .copied()
        .filter(|&(v, lo, hi)| !chunk_path(dir, v, lo, hi).exists())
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
            wall_hdr,
        };
        atomic::write(
            &chunk_path(dir, v, lo, hi),
            &serde_json::to_vec(&c).expect("chunk serialises"),
        )?;
    }
    Ok(Outcome::Complete)
}

/// Units of a shard that are present.
pub fn count_done(dir: &Path, study: &Study, shard: Shard, chunk: u64) -> (usize, usize) {
    let all = units(study, shard, chunk);
    let done = all
        .iter()
        .filter(|&&(v, lo, hi)| chunk_path(dir, v, lo, hi).exists())
        .count();
    (done, all.len())
}

/// Load the study's runs from folders whose shards together cover every seed exactly once.
/// `dirs` with their manifests; refuses missing, duplicated or foreign shards, naming them.
pub fn merge(study: &Study, dirs: &[(PathBuf, Manifest)]) -> Result<Vec<VariantRuns>, Error> {
    let reference = Manifest::new(study, Shard::WHOLE, 0).study;
    let mut count = None;
    let mut seen: Vec<Option<&PathBuf>> = Vec::new();
    for (d, m) in dirs {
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
        .map(|_| VariantRuns {
            runs: Vec::new(),
            curves: Vec::new(),
            evals: Vec::new(),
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
            for (uv, lo, hi) in units(study, m.shard, m.chunk) {
                if uv != v {
                    continue;
                }
                let c: Chunk = read_json(&chunk_path(d, v, lo, hi))?;
                if c.variant != v || c.lo != lo || c.hi != hi || c.runs.len() as u64 != hi - lo {
                    return Err(Error::Input(format!(
                        "{}: chunk {v}/{lo}-{hi} is inconsistent",
                        d.display()
                    )));
                }
                if study.variants[v].cfg.is_deep() && c.evals.len() != c.runs.len() {
                    return Err(Error::Input(format!(
                        "{}: chunk {v}/{lo}-{hi} of a deep variant has no evaluations",
                        d.display()
                    )));
                }
                variant_out.runs.extend(c.runs);
                variant_out.curves.extend(c.curves);
                variant_out.evals.extend(c.evals);
            }
        }
    }
    Ok(out)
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
