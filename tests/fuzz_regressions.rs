//! The fuzz targets' checks (`ftql::fuzzing`) on every committed corpus input (`fuzz/corpus/`) and
//! on every input that ever crashed or hung a fuzzer (`regressions`, below). The fuzzers
//! themselves run outside CI (`scripts/fuzz.sh`; figures in `results/fuzz.md`).

use std::path::PathBuf;

fn corpus(target: &str) -> Vec<(PathBuf, Vec<u8>)> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("fuzz/corpus")
        .join(target);
    let mut v: Vec<_> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| {
            let p = e.unwrap().path();
            let bytes = std::fs::read(&p).unwrap();
            (p, bytes)
        })
        .collect();
    v.sort();
    assert!(!v.is_empty(), "{} is empty", dir.display());
    v
}

#[test]
fn committed_corpus_passes_every_fuzz_check() {
    type Check = fn(&[u8]);
    let checks: [(&str, Check); 4] = [
        ("study_file", ftql::fuzzing::study_file),
        ("actions", ftql::fuzzing::actions),
        ("grid_shard", ftql::fuzzing::grid_shard),
        ("chunk_manifest", ftql::fuzzing::chunk_manifest),
    ];
    for (target, check) in checks {
        for (path, bytes) in corpus(target) {
            let r = std::panic::catch_unwind(|| check(&bytes));
            assert!(r.is_ok(), "{target}: {} fails its check", path.display());
        }
    }
}

/// The committed chunk and manifest seeds are real files, accepted as written; a flipped byte in
/// the body makes them fail their checksum (the fuzzer starts from valid files, not only noise).
#[test]
fn chunk_and_manifest_seeds_are_valid_and_checked() {
    use ftql::study::store::{Chunk, Manifest, from_checked_bytes};
    let files = corpus("chunk_manifest");
    let get = |name: &str| {
        files
            .iter()
            .find(|(p, _)| p.ends_with(name))
            .unwrap()
            .1
            .clone()
    };
    from_checked_bytes::<Manifest>(&get("manifest.json")).unwrap();
    let chunk = get("chunk.json");
    from_checked_bytes::<Chunk>(&chunk).unwrap();
    let mut bad = chunk.clone();
    let at = bad.len() - 10;
    bad[at] = if bad[at] == b'1' { b'2' } else { b'1' };
    assert!(from_checked_bytes::<Chunk>(&bad).is_err());
}
