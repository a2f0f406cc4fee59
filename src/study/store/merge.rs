//! Shards into one study: each folder checked to belong to it, every seed covered once, and the
//! runs read from its chunks or finished variants.

use super::{
    Manifest, Shard, chunk_path, count_done, finished_path, is_finished, older_format, read_chunk,
    read_finished, read_json, units,
};
use crate::engine::parallel::RunSummary;
use crate::error::Error;
use crate::learn::deep::eval::EvalResult;
use crate::study::curves::CurveSummary;
use crate::study::{Study, VariantRuns};
use std::path::{Path, PathBuf};

/// Load the study's runs from folders whose shards together cover every seed exactly once.
/// `dirs` with their manifests; refuses missing, duplicated or foreign shards, naming them.
// One piece: the refusals in the order a user meets them, then the load of what they allow.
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
pub(super) fn add_chunks(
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
